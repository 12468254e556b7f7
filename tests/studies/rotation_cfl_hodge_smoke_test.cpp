// Smoke tests of the studies rotation, cfl and hodge: each runs with --quick into a scratch
// directory, writes its CSVs, figures and summary, every headline number is finite, and the
// output does not depend on --threads (byte-identical CSVs), and every listed world model has its
// rows (the `model` column), its summary keys and its figures.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "common/csv.hpp"
#include "common/model_outputs.hpp"
#include "common/summary.hpp"
#include "studies/study_test_support.hpp"

namespace cwm::study {
namespace {
namespace fs = std::filesystem;
using testing::ScratchDir;
using testing::slurp;

fs::path study_executable(const std::string& name) { return fs::path(CWM_BINARY_DIR) / "studies" / name; }

// Runs `<study> --quick --out-dir <dir> --threads <n>` with stderr and stdout kept out of the
// test log; returns the exit status.
int run_quick(const std::string& study, const fs::path& dir, int threads) {
  // Built with an ostringstream: GCC 12 warns falsely (-Wrestrict) on "'" + std::string.
  std::ostringstream cmd;
  cmd << '\'' << study_executable(study).string() << "' --quick --out-dir '" << dir.string() << "' --threads "
      << threads << " >'" << dir.string() << ".log' 2>&1";
  const int status = std::system(cmd.str().c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct Expected {
  std::string study;
  std::vector<std::string> csvs;     // besides summary.csv
  std::vector<std::string> figures;  // stems: <stem>.png and <stem>.svg
  std::vector<std::string> keys;     // summary keys that must be present
  // Per world model (model_outputs.hpp): CSVs whose `model` column names every listed model,
  // summary keys and figure stems that exist under model_name_of(model, name) for each.
  std::vector<std::string> model_csvs;
  std::vector<std::string> model_keys;
  std::vector<std::string> model_figures;
};

const std::vector<Expected>& expected() {
  static const std::vector<Expected> e = {
      {"rotation",
       {"synthetic.csv", "slopes.csv", "table_orders.csv", "model.csv", "model_events.csv", "table_models.csv"},
       {"norm_error_multi_plane", "norm_error_single_plane", "boris_dimension", "boris_reference_dimension",
        "flow_error", "model_norm_error"},
       {"boris_reference_slope_multi", "naive_slope", "cayley_max_error", "model_t_max",
        "boris_tan_single_flow_max_error", "model_boris_tan_max_error"},
       {"model.csv", "model_events.csv", "table_models.csv"},
       {"model_t_median", "model_t_max", "model_boris_reference_max_error", "model_cayley_max_error"},
       {"model_norm_error"}},
      {"cfl",
       {"cells.csv", "table_models.csv"},
       {"clamped_vs_h_interior", "clamped_vs_h_near", "clamped_vs_r0", "boundary_gap", "step_over_l", "hyp_step_over_l"},
       {"blow_up_max", "left_ball_max", "step_over_l_max_all", "hyp_step_over_l_max_all", "clamped_interior_all",
        "clamped_interior_none", "recompute_diff"},
       {"cells.csv", "table_models.csv"},
       {"blow_up_max", "kick_over_fmax_max", "clamped_default_interior", "recompute_diff"},
       {"clamped_vs_h_interior", "step_over_l", "hyp_step_over_l"}},
      {"hodge",
       {"steps.csv", "by_t.csv", "conservativity.csv", "table_diagnostic.csv", "table_verdict.csv"},
       {"harmonic_ratio", "ratios"},
       {"harmonic_max", "harmonic_max_float", "hodge_loss", "defect", "solenoidal_mean", "certified_unhealthy"},
       {"steps.csv", "by_t.csv", "conservativity.csv", "table_diagnostic.csv", "table_verdict.csv"},
       {"harmonic_max", "conservative_mean", "solenoidal_mean", "defect", "reference_healthy", "decomposition_conservative",
        "decomposition_defect", "decomposition_healthy"},
       {}},
  };
  return e;
}

// gtest prints a parameter on failure; the study's name says which one.
void PrintTo(const Expected& e, std::ostream* os) { *os << e.study; }

class StudySmoke : public ::testing::TestWithParam<Expected> {};

TEST_P(StudySmoke, QuickRunWritesFilesWithFiniteHeadlinesIndependentOfThreads) {
  const Expected& e = GetParam();
  ASSERT_TRUE(fs::exists(study_executable(e.study)))
      << study_executable(e.study) << " is missing: build the study targets before the tests";
  ScratchDir scratch;
  const fs::path one = scratch.path() / "threads1", two = scratch.path() / "threads2";
  ASSERT_EQ(run_quick(e.study, one, 1), 0) << slurp(one.string() + ".log");
  ASSERT_EQ(run_quick(e.study, two, 2), 0) << slurp(two.string() + ".log");

  std::vector<std::string> files = e.csvs;
  files.push_back("summary.csv");
  for (const auto& stem : e.figures) files.push_back(stem + ".png"), files.push_back(stem + ".svg");
  for (const auto& f : files) {
    ASSERT_TRUE(fs::exists(one / f)) << e.study << ": " << f << " was not written";
    EXPECT_GT(fs::file_size(one / f), 0u) << e.study << ": " << f << " is empty";
  }
  // No staging directory is left behind.
  for (const auto& entry : fs::directory_iterator(one))
    EXPECT_NE(entry.path().filename().string().rfind(".staging-", 0), 0u) << entry.path();

  // Every CSV carries the provenance header, marks the quick run, and is identical whatever --threads.
  for (const auto& f : e.csvs) {
    const CsvTable t = CsvTable::read(one / f);
    EXPECT_EQ(t.meta("study"), e.study) << f;
    EXPECT_EQ(t.meta("quick"), "true") << f;
    EXPECT_TRUE(t.has_meta("git")) << f;
    EXPECT_TRUE(t.has_meta("config")) << f;
    EXPECT_GT(t.rows(), 0u) << f;
    EXPECT_EQ(slurp(one / f), slurp(two / f)) << e.study << ": " << f << " depends on --threads";
  }
  EXPECT_EQ(slurp(one / "summary.csv"), slurp(two / "summary.csv"));

  // Every headline number is finite, and the expected keys are there.
  const std::vector<SummaryEntry> summary = read_summary(CsvTable::read(one / "summary.csv"));
  for (const auto& entry : summary) {
    double v = 0;
    ASSERT_TRUE(parse_double(entry.value, v)) << e.study << ": " << entry.key << " = " << entry.value;
    EXPECT_TRUE(std::isfinite(v)) << e.study << ": " << entry.key << " = " << entry.value;
  }
  for (const auto& key : e.keys)
    EXPECT_TRUE(std::any_of(summary.begin(), summary.end(), [&](const SummaryEntry& s) { return s.key == key; }))
        << e.study << ": summary has no key " << key;

  // Every listed model (at least the default and one other) has its rows, keys and figures.
  const std::vector<StudyModel> models = listed_models();
  ASSERT_GE(models.size(), 2u) << "results/model/models.json lists fewer than two models";
  for (const StudyModel& m : models) {
    for (const auto& f : e.model_csvs)
      EXPECT_GT(CsvTable::read(one / f).where("model", m.name).rows(), 0u) << e.study << ": " << f << " has no rows of model " << m.name;
    for (const auto& key : e.model_keys) {
      const std::string k = model_name_of(m, key);
      EXPECT_TRUE(std::any_of(summary.begin(), summary.end(), [&](const SummaryEntry& s) { return s.key == k; }))
          << e.study << ": summary has no key " << k;
    }
    for (const auto& stem : e.model_figures)
      EXPECT_TRUE(fs::exists(one / (model_name_of(m, stem) + ".png"))) << e.study << ": no figure " << model_name_of(m, stem);
  }
}

std::string name_of(const ::testing::TestParamInfo<Expected>& info) { return info.param.study; }

INSTANTIATE_TEST_SUITE_P(S1, StudySmoke, ::testing::ValuesIn(expected()), name_of);

// Headline numbers of the quick runs that hold whatever the sweep size: they follow from the
// algebra of the rotation variants and of the Hodge diagnostic, not from the model's weights.
TEST(StudySmokeFindings, RotationOrdersAndHodgeRounding) {
  ScratchDir scratch;
  ASSERT_TRUE(fs::exists(study_executable("rotation")) && fs::exists(study_executable("hodge")));
  ASSERT_EQ(run_quick("rotation", scratch.path() / "rotation", 1), 0);
  ASSERT_EQ(run_quick("hodge", scratch.path() / "hodge", 1), 0);
  auto value = [&](const std::string& study, const std::string& key) {
    for (const auto& e : read_summary(CsvTable::read(scratch.path() / study / "summary.csv")))
      if (e.key == key) {
        double v = 0;
        EXPECT_TRUE(parse_double(e.value, v));
        return v;
      }
    ADD_FAILURE() << study << " has no summary key " << key;
    return std::nan("");
  };
  EXPECT_NEAR(value("rotation", "boris_reference_slope_multi"), 4.0, 0.1);
  EXPECT_NEAR(value("rotation", "naive_slope"), 2.0, 0.1);
  EXPECT_NEAR(value("rotation", "cayley_flow_slope"), 3.0, 0.1);
  EXPECT_LT(value("rotation", "cayley_max_error"), 1e-14);
  EXPECT_LT(value("rotation", "exp_max_error"), 1e-14);
  EXPECT_LT(value("rotation", "boris_single_max_error"), 1e-14);
  EXPECT_LT(value("rotation", "boris_tan_single_flow_max_error"), 1e-13);  // exp(2T)'s angle on one plane
  EXPECT_GT(value("rotation", "boris_multi_max_error"), 1e-6);  // multi-plane fields break classic Boris
  EXPECT_LT(value("hodge", "harmonic_max_over_roundoff"), 100.0);
  EXPECT_LT(value("hodge", "harmonic_max_float_over_roundoff"), 100.0);
  EXPECT_GT(value("hodge", "defect"), 0.0);
}

}  // namespace
}  // namespace cwm::study
