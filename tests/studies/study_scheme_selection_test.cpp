// --scheme on the studies (issue 15 part 1): `sampling --scheme ...` runs on exactly the schemes
// given, records them in the header, and a scheme the study runs anyway gives the same numbers as
// in the study's own run when it sits at the same place in the list (the replica streams are keyed
// by position). Bad schemes and variants are one-line errors with nothing written.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>

#include "common/csv.hpp"
#include "common/scheme_options.hpp"
#include "core/types.hpp"
#include "studies/study_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using cwm::study::CsvTable;
using cwm::study::testing::ScratchDir;
using cwm::study::testing::slurp;

int run(const std::string& args, const fs::path& dir) {
  const std::string cmd = (fs::path(CWM_BINARY_DIR) / "studies" / "sampling").string() + " --quick --threads 2 --out-dir '" +
                          dir.string() + "' " + args + " >'" + dir.string() + ".out' 2>'" + dir.string() + ".err' </dev/null";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A table's text without its header lines (the header records the selection, so it differs).
std::string body_of(const CsvTable& t) {
  std::string out, line;
  std::istringstream in(t.to_text());
  while (std::getline(in, line))
    if (!line.starts_with("#")) out += line + "\n";
  return out;
}

std::set<std::string> schemes_in(const fs::path& csv) {
  const std::vector<std::string> v = CsvTable::read(csv).strings("scheme");
  return {v.begin(), v.end()};
}

TEST(StudySchemeSelection, SamplingRunsExactlyTheGivenSchemes) {
  ScratchDir scratch;
  const fs::path own = scratch.path() / "own", mine = scratch.path() / "mine";
  ASSERT_EQ(run("", own), 0) << slurp(own.string() + ".err");
  ASSERT_EQ(run("--scheme BAOAB --scheme 'B/2 A/2 O A/2 B/2' --scheme 'B A O'", mine), 0) << slurp(mine.string() + ".err");
  const std::set<std::string> given = {"BAOAB", "B/2 A/2 O A/2 B/2", "B A O"};
  for (const char* f : {"flat.csv", "ball.csv", "flat_replicas.csv", "ball_replicas.csv"})
    EXPECT_EQ(schemes_in(mine / f), given) << f;
  // BAOAB is first in both lists: the same streams, so the same rows, byte for byte (the
  // header lines differ: they record the selection).
  const CsvTable a = CsvTable::read(own / "flat.csv").where("scheme", "BAOAB");
  const CsvTable b = CsvTable::read(mine / "flat.csv").where("scheme", "BAOAB");
  ASSERT_GT(a.rows(), 0u);
  EXPECT_EQ(body_of(a), body_of(b));
  // The preset written out as a string has the preset's exact discrete law (the Lyapunov
  // solution depends only on the letters) and no closed form.
  const CsvTable s = CsvTable::read(mine / "flat.csv").where("scheme", "B/2 A/2 O A/2 B/2");
  EXPECT_EQ(s.strings("x2_exact"), b.strings("x2_exact"));
  for (const std::string& c : s.strings("x2_closed")) EXPECT_EQ(c, "nan");
  // The header records the selection with its variants.
  const CsvTable t = CsvTable::read(mine / "flat.csv");
  EXPECT_NE(t.meta("config").find("\"label\":\"B A O\""), std::string::npos) << t.meta("config");
  // The summary keys of a scheme string are made of letters, digits and '_'.
  EXPECT_NE(slurp(mine / "summary.csv").find("flat_b_a_o_x2_rel_error_max"), std::string::npos);
}

TEST(StudySchemeSelection, BadSchemesAreOneLineErrorsWithNothingWritten) {
  ScratchDir scratch;
  for (const std::string& args : {std::string("--scheme 'B/2 Q B/2'"), std::string("--scheme BAOAB --scheme BAOAB"),
                                  std::string("--scheme BAOAB --rotation sideways")}) {
    const fs::path dir = scratch.path() / ("bad" + std::to_string(args.size()));
    EXPECT_NE(run(args, dir), 0) << args;
    const std::string err = slurp(dir.string() + ".err");
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << args << ": " << err;
    EXPECT_FALSE(fs::exists(dir / "flat.csv")) << args;
  }
}

TEST(StudySchemeSelection, ResolveAppliesTheOverridesToEveryScheme) {
  cwm::study::SchemeOptions o;
  o.schemes = {"BAOAB", "seed"};
  o.rotation = "cayley";
  const auto v = cwm::study::resolve_schemes(o);
  ASSERT_EQ(v.size(), 2u);
  for (const auto& c : v) EXPECT_EQ(c.variants.rotation, cwm::RotationVariant::Cayley) << c.label;
  EXPECT_EQ(cwm::study::schemes_json(v)[1]["rotation"], "cayley");
  o.rotation = "no-such";
  EXPECT_THROW(cwm::study::resolve_schemes(o), cwm::InputError);
}

}  // namespace
