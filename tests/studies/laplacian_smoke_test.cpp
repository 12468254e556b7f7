// Smoke test of the laplacian study: a --quick run writes its CSV, figures and summary, the
// headline numbers are finite, the structural findings hold even on the reduced sweep (probe
// noise vanishes for a diagonal Hessian, and dominates the finite-difference part at eps = 1e-3),
// and the output does not depend on --threads.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "common/csv.hpp"
#include "common/summary.hpp"
#include "studies/study_test_support.hpp"

namespace cwm::study {
namespace {
namespace fs = std::filesystem;

int run(const fs::path& dir, int threads) {
  const std::string cmd = std::string("'") + (fs::path(CWM_BINARY_DIR) / "studies" / "laplacian").string() + "' --quick --out-dir '" +
                          dir.string() + "' --threads " + std::to_string(threads) + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(LaplacianStudy, QuickRun) {
  testing::ScratchDir scratch;
  const fs::path one = scratch.path() / "t1", two = scratch.path() / "t2";
  ASSERT_EQ(run(one, 1), 0);
  ASSERT_EQ(run(two, 2), 0);
  for (const std::string f : {"errors.csv", "summary.csv", "error_vs_probes.png", "error_vs_probes.svg",
                              "error_vs_eps.png", "error_vs_eps.svg"})
    EXPECT_TRUE(fs::exists(one / f) && fs::file_size(one / f) > 0) << f;
  EXPECT_EQ(testing::slurp((one / "errors.csv").string()), testing::slurp((two / "errors.csv").string()));
  std::map<std::string, double> v;
  for (const auto& e : read_summary(CsvTable::read(one / "summary.csv"))) v[e.key] = std::stod(e.value);
  for (const auto& [k, x] : v) EXPECT_TRUE(std::isfinite(x)) << k;
  EXPECT_EQ(v.at("quadratic_probe_error"), 0.0);
  EXPECT_GT(v.at("reference_probe_error"), 100 * v.at("reference_fd_error"));
  EXPECT_LT(v.at("probe_error_slope"), -0.3);
}

}  // namespace
}  // namespace cwm::study
