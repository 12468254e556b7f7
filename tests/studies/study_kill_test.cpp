// A study (laplacian --quick) killed (SIGKILL) at seeded random moments while it replaces the
// results of an earlier run with another seed: every file in the output directory is the
// complete old one or the complete new one, and anything else is a staging directory
// (common/output_dir.hpp), which the next run removes.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "robust/kill_support.hpp"
#include "studies/study_test_support.hpp"

namespace cwm::study {
namespace {
namespace fs = std::filesystem;

std::map<std::string, std::string> files_of(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) out[e.path().filename().string()] = testing::slurp(e.path());
  return out;
}

TEST(StudyKill, EveryResultFileIsTheCompleteOldOrNewOne) {
  testing::ScratchDir scratch;
  const fs::path old_dir = scratch.path() / "old", new_dir = scratch.path() / "new", out = scratch.path() / "out";
  // Appended, not "literal" + string: GCC 12's -Wrestrict false positive on that form.
  std::string study(1, '\'');
  study += testing::study_executable("laplacian").string();
  study += "' --quick --threads 1 ";
  ASSERT_GT(cwm::test::seconds_to_run(study + "--seed 1 --out-dir '" + old_dir.string() + "'"), 0);
  const double seconds = cwm::test::seconds_to_run(study + "--seed 2 --out-dir '" + new_dir.string() + "'");
  ASSERT_GT(seconds, 0);
  const auto old_files = files_of(old_dir), new_files = files_of(new_dir);
  ASSERT_FALSE(new_files.empty());
  ASSERT_NE(old_files.at("errors.csv"), new_files.at("errors.csv"));

  int killed = 0;
  for (std::uint64_t k = 0; k < 6; ++k) {
    fs::remove_all(out);
    fs::copy(old_dir, out);
    killed += cwm::test::run_and_kill_after(study + "--seed 2 --out-dir '" + out.string() + "'",
                                            seconds * 1.1 * cwm::test::kill_fraction(1819, k));
    for (const auto& e : fs::directory_iterator(out)) {
      const std::string name = e.path().filename().string();
      if (!e.is_regular_file()) {
        EXPECT_TRUE(cwm::test::is_recognised_temporary(e.path())) << "kill " << k << ": " << name;
        continue;
      }
      const std::string now = testing::slurp(e.path());
      const bool is_old = old_files.count(name) && old_files.at(name) == now;
      const bool is_new = new_files.count(name) && new_files.at(name) == now;
      EXPECT_TRUE(is_old || is_new) << "kill " << k << ": " << name << " is neither the old nor the new file";
    }
  }
  EXPECT_GT(killed, 0) << "no run was still going when its kill came";
}

}  // namespace
}  // namespace cwm::study
