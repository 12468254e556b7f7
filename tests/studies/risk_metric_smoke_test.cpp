// Smoke test of the risk_metric study: --quick on every listed model writes its CSVs, figures and
// summary (finite numbers, per-model keys, output independent of --threads), the numbers satisfy
// what they are by definition (s >= 1, the R1 ratios in [0, 1], the base and adapted kinetic
// temperatures equal at alpha_r = 0), and bad input gets a one-line error and leaves no output.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "common/csv.hpp"
#include "common/model_outputs.hpp"
#include "common/study_models.hpp"
#include "common/summary.hpp"
#include "studies/study_test_support.hpp"

namespace cwm::study {
namespace {
namespace fs = std::filesystem;
using testing::run_study;
using testing::ScratchDir;
using testing::slurp;
using testing::study_executable;

const std::vector<std::string> kCsvs = {"shells.csv", "freeze.csv", "well.csv", "table_models.csv", "summary.csv"};

TEST(RiskMetricSmoke, QuickRunOnEveryModelIsConsistentAndThreadIndependent) {
  ASSERT_TRUE(fs::exists(study_executable("risk_metric"))) << "build the target risk_metric first";
  ScratchDir scratch;
  const fs::path one = scratch.path() / "threads1", two = scratch.path() / "threads2";
  ASSERT_EQ(run_study("risk_metric", "--quick --threads 1 --out-dir '" + one.string() + "'", one), 0)
      << slurp(one.string() + ".err");
  ASSERT_EQ(run_study("risk_metric", "--quick --threads 2 --out-dir '" + two.string() + "'", two), 0)
      << slurp(two.string() + ".err");
  for (const std::string& f : kCsvs) {
    ASSERT_TRUE(fs::exists(one / f)) << f << " was not written";
    const CsvTable t = CsvTable::read(one / f);
    EXPECT_EQ(t.meta("study"), "risk_metric") << f;
    EXPECT_EQ(t.meta("quick"), "true") << f;
    EXPECT_EQ(slurp(one / f), slurp(two / f)) << f << " depends on --threads";
  }
  const std::vector<StudyModel> models = listed_models();
  std::map<std::string, double> v;
  for (const SummaryEntry& e : read_summary(CsvTable::read(one / "summary.csv")))
    ASSERT_TRUE(parse_double(e.value, v[e.key])) << e.key << " = " << e.value;
  for (const auto& [key, value] : v) EXPECT_TRUE(std::isfinite(value)) << key << " = " << value;
  EXPECT_EQ(v.at("models"), double(models.size()));
  for (const StudyModel& m : models) {
    auto at = [&](const std::string& key) {
      const std::string k = model_name_of(m, key);
      EXPECT_TRUE(v.count(k)) << "summary has no key " << k;
      return v.count(k) ? v.at(k) : std::nan("");
    };
    for (const std::string key : {"delta_median", "delta_min", "negative_fraction", "force_share_median"}) {
      EXPECT_GE(at(key), 0.0) << m.name << " " << key;
      EXPECT_LE(at(key), 1.0 + 1e-12) << m.name << " " << key;
    }
    EXPECT_GE(at("s_median"), 1.0) << m.name;
    EXPECT_GE(at("freeze_a0p1_s_median"), 1.0) << m.name;
    EXPECT_GE(at("freeze_a0p1_change_max"), at("freeze_a0p1_change_median")) << m.name;
    EXPECT_TRUE(std::isfinite(at("force_part_slope")) && std::isfinite(at("curl_part_slope"))) << m.name;
    EXPECT_TRUE(fs::exists(one / (model_name_of(m, "tensor_parts") + ".png"))) << m.name;
  }
  for (const std::string drift : {"seed", "geodesic"}) {
    const std::string w = "well_" + drift + "_a";
    // At alpha_r = 0, s = 1: both kinetic temperatures are the same number.
    EXPECT_EQ(v.at(w + "0_kinetic_base"), v.at(w + "0_kinetic_adapted")) << drift;
    EXPECT_EQ(v.at(w + "0_s_mean"), 1.0) << drift;
    EXPECT_GT(v.at(w + "1_s_mean"), 1.0) << drift;
    EXPECT_GT(v.at(w + "1_rho2_se"), 0.0) << drift;
    // The adapted law weights the outer shells by s^D >= 1: it lies further out than the base law.
    EXPECT_GT(v.at(w + "1_rho2_adapted"), v.at(w + "1_rho2_base")) << drift;
  }
}

// Bad input: one line on stderr naming the problem, a nonzero exit, and nothing written.
TEST(RiskMetricSmoke, BadInputGetsOneLineAndNoOutput) {
  testing::expect_bad_options_refused(
      "risk_metric", {{"--models no-such-model", "no-such-model"}, {"--points 0", "points"}, {"--traj-steps -3", "traj-steps"}});
}

}  // namespace
}  // namespace cwm::study
