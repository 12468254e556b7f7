// Smoke test of the operating_point study: --quick on every listed model writes its CSVs, figures
// and summary (finite headline numbers, per-model keys, output independent of --threads), the
// references are accurate far below the errors they measure, and bad input gets a one-line error
// and leaves no output behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "common/csv.hpp"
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

const std::vector<std::string> kCsvs = {"errors_t.csv", "errors_h.csv", "orders.csv", "table_contributions.csv",
                                        "table_squashing.csv"};

// The summary-key prefix of a model name ("torch-d32" -> "torch_d32").
std::string key_of(const std::string& name) {
  std::string k = name;
  std::replace(k.begin(), k.end(), '-', '_');
  return k;
}

std::map<std::string, double> numbers(const fs::path& summary) {
  std::map<std::string, double> out;
  for (const SummaryEntry& e : read_summary(CsvTable::read(summary))) {
    double v = 0;
    EXPECT_TRUE(parse_double(e.value, v)) << e.key << " = " << e.value;
    out[e.key] = v;
  }
  return out;
}

TEST(OperatingPointSmoke, QuickRunOnEveryModelIsFiniteAccurateAndThreadIndependent) {
  ASSERT_TRUE(fs::exists(study_executable("operating_point"))) << "build the target operating_point first";
  ScratchDir scratch;
  const fs::path one = scratch.path() / "threads1", two = scratch.path() / "threads2";
  ASSERT_EQ(run_study("operating_point", "--quick --threads 1 --out-dir '" + one.string() + "'", one), 0)
      << slurp(one.string() + ".err");
  ASSERT_EQ(run_study("operating_point", "--quick --threads 2 --out-dir '" + two.string() + "'", two), 0)
      << slurp(two.string() + ".err");

  const std::vector<StudyModel> models = listed_models();
  std::vector<std::string> files = kCsvs;
  files.push_back("summary.csv");
  for (const StudyModel& m : models)
    for (const std::string stem : {"error_t_", "error_h_"})
      for (const char* ext : {".png", ".svg"}) files.push_back(stem + key_of(m.name) + ext);
  for (const std::string& f : files) {
    ASSERT_TRUE(fs::exists(one / f)) << f << " was not written";
    EXPECT_GT(fs::file_size(one / f), 0u) << f;
  }
  for (const std::string& f : kCsvs) {
    const CsvTable t = CsvTable::read(one / f);
    EXPECT_EQ(t.meta("study"), "operating_point") << f;
    EXPECT_EQ(t.meta("quick"), "true") << f;
    EXPECT_TRUE(t.has_meta("git") && t.has_meta("config")) << f;
    EXPECT_GT(t.rows(), 0u) << f;
    EXPECT_EQ(slurp(one / f), slurp(two / f)) << f << " depends on --threads";
  }
  EXPECT_EQ(slurp(one / "summary.csv"), slurp(two / "summary.csv"));

  const std::map<std::string, double> v = numbers(one / "summary.csv");
  for (const auto& [key, value] : v) EXPECT_TRUE(std::isfinite(value)) << key << " = " << value;
  EXPECT_EQ(v.at("models"), double(models.size()));
  for (const StudyModel& m : models) {
    const std::string k = key_of(m.name) + "_";
    for (const std::string key : {"error_step", "error_horizon", "splitting_error_horizon", "t_q50", "order_horizon_deployed",
                                  "order_horizon_deployed_se", "error_horizon_without_squash", "continuous_limit",
                                  "error_step_without_squash_kick", "error_step_without_squash_drift",
                                  "squash_kick_only_shift_step", "squash_drift_only_shift_step", "squash_both_shift_step",
                                  "curl_angle_q50", "curl_ratio_q50", "curl_friction_q50", "curl_reflect_fraction"})
      EXPECT_TRUE(v.count(k + key)) << "summary has no key " << k + key;
    // The references agree with their half-tolerance solutions far below every error they measure.
    EXPECT_LT(v.at(k + "reference_floor"), 1e-6) << m.name;
    EXPECT_LT(v.at(k + "reference_floor"), 1e-3 * v.at(k + "error_step")) << m.name;
    EXPECT_LT(v.at(k + "reference_floor"), 1e-3 * v.at(k + "splitting_error_horizon")) << m.name;
  }
}

// The two squashings apart (table_squashing.csv): four rows per model, each row's errors those of
// the configuration it names (kick squashing only = drift squashing off, and so on), the
// unsquashed row no distance from itself, and the squashings' perturbations real at h = 0.01.
TEST(OperatingPointSmoke, SquashingTableSplitsTheKickAndTheDriftSquashing) {
  ScratchDir scratch;
  const fs::path out = scratch.path() / "out";
  ASSERT_EQ(run_study("operating_point", "--quick --threads 2 --models default,torch-d32 --out-dir '" + out.string() + "'", out), 0)
      << slurp(out.string() + ".err");
  const std::map<std::string, double> v = numbers(out / "summary.csv");
  const CsvTable t = CsvTable::read(out / "table_squashing.csv");
  for (const std::string model : {"default", "torch-d32"}) {
    const std::string k = key_of(model) + "_";
    const CsvTable rows = t.where("model", model);
    ASSERT_EQ(rows.rows(), 4u) << model;
    auto cell = [&](const std::string& squashing, const std::string& column) {
      const std::vector<double> x = rows.where("squashing", squashing).numbers(column);
      EXPECT_EQ(x.size(), 1u) << model << " " << squashing;
      return x.empty() ? std::nan("") : x.front();
    };
    EXPECT_EQ(cell("both (deployed)", "one-step error"), v.at(k + "error_step")) << model;
    EXPECT_EQ(cell("kick only", "one-step error"), v.at(k + "error_step_without_squash_drift")) << model;
    EXPECT_EQ(cell("drift only", "one-step error"), v.at(k + "error_step_without_squash_kick")) << model;
    EXPECT_EQ(cell("none", "one-step error"), v.at(k + "error_step_without_squash")) << model;
    EXPECT_EQ(cell("none", "horizon error"), v.at(k + "error_horizon_without_squash")) << model;
    EXPECT_EQ(cell("none", "one-step shift from unsquashed"), 0.0) << model;
    EXPECT_EQ(cell("kick only", "one-step shift from unsquashed"), v.at(k + "squash_kick_only_shift_step")) << model;
    // Both squashings are smooth (psi(x) = X x / (X + |x|) < x for every x != 0), so each one
    // perturbs the step by itself.
    EXPECT_GT(v.at(k + "squash_both_shift_step"), 0.0) << model;
    EXPECT_GT(v.at(k + "squash_kick_only_shift_step"), 0.0) << model;
    EXPECT_GT(v.at(k + "squash_drift_only_shift_step"), 0.0) << model;
  }
}

// Bad input: one line on stderr naming the problem, a nonzero exit, and nothing written.
TEST(OperatingPointSmoke, BadInputGetsOneLineAndNoOutput) {
  testing::expect_bad_options_refused(
      "operating_point", {{"--models no-such-model", "no-such-model"}, {"--batch 0", "batch"}, {"--rtol -1", "rtol"}});
}

}  // namespace
}  // namespace cwm::study
