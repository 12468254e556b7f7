// Smoke test of the convergence, energy_drift and sampling studies: each runs with --quick into a
// scratch --out-dir, writes its files, and its headline numbers are finite; a second run with
// another --threads reproduces every CSV byte for byte. Convergence and energy_drift run on every
// listed world model: each has its fields (`world_model<suffix>`), summary keys and figures.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "common/csv.hpp"
#include "common/model_outputs.hpp"
#include "common/summary.hpp"
#include "studies/study_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using cwm::study::CsvTable;
using cwm::study::testing::ScratchDir;
using cwm::study::testing::slurp;

struct StudyCase {
  std::string name;
  std::vector<std::string> files;     // must exist after the run (figures: the stem, .png and .svg checked)
  std::vector<std::string> figures;
  std::vector<std::string> headline;  // summary keys that must be finite numbers
  // Per world model (model_outputs.hpp): CSV files whose `field` column holds
  // model_name_of(model, field) for every listed model, and summary keys / figure stems that
  // exist under model_name_of(model, name).
  std::vector<std::pair<std::string, std::string>> model_fields;  // (csv, field base)
  std::vector<std::string> model_keys;
  std::vector<std::string> model_figures;
};

const std::vector<StudyCase>& cases() {
  static const std::vector<StudyCase> c = {
      {"convergence",
       {"summary.csv", "errors.csv", "orders.csv", "references.csv", "table_orders.csv", "table_rotation_orders.csv",
        "table_models.csv"},
       {"presets_harmonic", "presets_world_model", "seed_systems", "drifts_hamiltonian", "drifts_stated",
        "rotations_curl_multi", "rotations_world_model"},
       {"baoab_order", "aboba_order", "obabo_order", "babo_order", "vv_slope", "baoab_strang_order", "baoab_wm_order_lsq",
        "seed_exact_order", "seed_geodesic_order", "baoab_seed_drift_order", "baoab_naive_order_curl",
        "seed_best_error", "reference_floor"},
       {{"orders.csv", "world_model"}, {"errors.csv", "world_model"}, {"table_orders.csv", ""}},
       {"baoab_wm_order", "wm_beta_curl", "seed_wm_best_error", "wm_own_curl_rate"},
       {"presets_world_model", "rotations_world_model"}},
      {"energy_drift",
       {"summary.csv", "energy.csv", "growth.csv", "h_scaling.csv", "world_model.csv", "world_model_power.csv",
        "table_models.csv", "table_exact_models.csv"},
       {"envelope_harmonic", "variants_curl_multi", "energy_error", "h_scaling", "energy_world_model",
        "energy_world_model_design_sign", "power_world_model_design_sign"},
       {"baoab_envelope", "baoab_growth", "seed_envelope", "aboba_envelope", "baoab_h_slope", "wm_flip_baoab_energy_error_max",
        "wm_flip_baoab_mismatch_rel", "wm_flip_baoab_dense_change", "wm_flip_baoab_dense_control_work",
        "wm_flip_baoab_dense_mismatch_work", "wm_baoab_mismatch_rel", "wm_baoab_clamp_fraction",
        "wm_baoab_energy_error_max_before_clamp", "wm_exact_baoab_mismatch_rel", "wm_exact_free_flip_baoab_energy_error_max"},
       {{"world_model.csv", "world_model"}, {"world_model.csv", "world_model_design_sign"},
        {"world_model_power.csv", "world_model"}, {"world_model.csv", "world_model_exact"},
        {"world_model.csv", "world_model_exact_uncontrolled_design_sign"}},
       {"wm_baoab_mismatch_rel", "wm_flip_baoab_energy_error_max", "wm_seed_energy_error_final", "wm_h",
        "wm_exact_baoab_mismatch_rel", "wm_exact_free_baoab_energy_error_max"},
       {"energy_world_model", "power_world_model_design_sign", "energy_exact"}},
      {"sampling",
       {"summary.csv", "flat.csv", "flat_replicas.csv", "flat_exact.csv", "ball.csv", "ball_replicas.csv",
        "ball_histogram.csv", "ball_exact_density.csv", "table_flat.csv"},
       {"flat_x2", "flat_T_kin", "flat_T_conf", "ball_rho2", "ball_T_kin", "ball_T_conf", "radial_density", "ball_tv"},
       {"closed_form_vs_lyapunov", "flat_max_z_score", "flat_baoab_x2_rel_error_max", "flat_seed_x2_rel_error_max",
        "flat_aboba_tkin_max", "ball_rho2_exact", "ball_baoab_rho2_rel_error_max", "ball_seed_tconf_max",
        "ball_obabo_tv_hist"},
       {},
       {},
       {}},
  };
  return c;
}

fs::path study_binary(const std::string& name) { return fs::path(CWM_BINARY_DIR) / "studies" / name; }

int run(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Runs `study --quick --out-dir dir --threads n`; returns the exit code.
int run_quick(const std::string& study, const fs::path& dir, int threads) {
  return run(study_binary(study).string() + " --quick --out-dir '" + dir.string() + "' --threads " +
             std::to_string(threads) + " >'" + (dir.string() + ".out") + "' 2>'" + (dir.string() + ".err") + "' </dev/null");
}

class S2Smoke : public ::testing::TestWithParam<StudyCase> {};

TEST_P(S2Smoke, QuickRunWritesFilesWithFiniteHeadlinesAndIsThreadIndependent) {
  const StudyCase& c = GetParam();
  ASSERT_TRUE(fs::exists(study_binary(c.name)))
      << study_binary(c.name) << " is missing: build the target `" << c.name << "` first";
  ScratchDir scratch;
  const fs::path one = scratch.path() / "threads1", two = scratch.path() / "threads2";
  ASSERT_EQ(run_quick(c.name, one, 1), 0) << slurp(one.string() + ".err");

  for (const std::string& f : c.files) EXPECT_TRUE(fs::exists(one / f)) << c.name << ": missing " << f;
  for (const std::string& f : c.figures)
    for (const char* ext : {".png", ".svg"}) {
      const fs::path p = one / (f + ext);
      EXPECT_TRUE(fs::exists(p) && fs::file_size(p) > 0) << c.name << ": missing figure " << p.filename();
    }
  // No staging directory is left behind.
  for (const auto& e : fs::directory_iterator(one))
    EXPECT_FALSE(e.path().filename().string().starts_with(".staging")) << e.path();

  const CsvTable summary = CsvTable::read(one / "summary.csv");
  EXPECT_EQ(summary.meta("study"), c.name);
  EXPECT_EQ(summary.meta("quick"), "true");
  std::map<std::string, std::string> values;
  for (const auto& e : cwm::study::read_summary(summary)) values[e.key] = e.value;
  for (const std::string& k : c.headline) {
    ASSERT_TRUE(values.count(k)) << c.name << ": summary has no key " << k;
    double v = 0;
    ASSERT_TRUE(cwm::study::parse_double(values[k], v)) << c.name << ": " << k << " = '" << values[k] << "'";
    EXPECT_TRUE(std::isfinite(v)) << c.name << ": " << k << " = " << values[k];
  }

  if (c.name == "convergence") {
    // An order is reported only over a settled window, with its standard error and window;
    // otherwise the row says why not, and the order is NaN.
    const CsvTable orders = CsvTable::read(one / "orders.csv");
    const std::vector<std::string> status = orders.strings("order_status");
    const std::vector<double> order = orders.numbers("order"), se = orders.numbers("order_se");
    const std::vector<double> h_min = orders.numbers("window_h_min"), h_max = orders.numbers("window_h_max");
    size_t asymptotic = 0;
    for (size_t r = 0; r < status.size(); ++r) {
      const bool reported = status[r] == "asymptotic";
      asymptotic += reported;
      EXPECT_EQ(std::isfinite(order[r]), reported) << "orders.csv row " << r << ": " << status[r];
      if (reported) {
        EXPECT_TRUE(se[r] >= 0 && h_min[r] <= h_max[r]) << "orders.csv row " << r;
      }
    }
    EXPECT_GT(asymptotic, 0u);
    EXPECT_EQ(values["vv_order"], "nan") << "VV does not converge to the model with friction: no order";
  }

  // Every listed world model (at least two) has its fields, keys and figures. table_orders.csv
  // (base "") has a column per world-model field instead.
  const std::vector<cwm::study::StudyModel> models = cwm::study::listed_models();
  if (!c.model_keys.empty()) {
    ASSERT_GE(models.size(), 2u) << "results/model/models.json lists fewer than two models";
  }
  for (const cwm::study::StudyModel& m : models) {
    for (const auto& [csv, base] : c.model_fields) {
      const CsvTable t = CsvTable::read(one / csv);
      if (base.empty()) EXPECT_TRUE(t.has_column(cwm::study::model_name_of(m, "world_model"))) << c.name << ": " << csv;
      else EXPECT_GT(t.where("field", cwm::study::model_name_of(m, base)).rows(), 0u)
          << c.name << ": " << csv << " has no rows of field " << cwm::study::model_name_of(m, base);
    }
    for (const std::string& k : c.model_keys) EXPECT_TRUE(values.count(cwm::study::model_name_of(m, k))) << c.name << ": no key " << cwm::study::model_name_of(m, k);
    for (const std::string& f : c.model_figures)
      EXPECT_TRUE(fs::exists(one / (cwm::study::model_name_of(m, f) + ".png"))) << c.name << ": no figure " << cwm::study::model_name_of(m, f);
    // The exact conservative force is the gradient of Phi_eff along its own trajectories.
    if (c.name == "energy_drift")
      for (const std::string k : {"wm_exact_baoab_mismatch_rel", "wm_exact_seed_mismatch_rel"}) {
        double v = 1;
        EXPECT_TRUE(cwm::study::parse_double(values[cwm::study::model_name_of(m, k)], v));
        EXPECT_LT(v, 1e-8) << m.name << ": " << k;
      }
  }

  // Every CSV is the same with two threads: the work split decides when items run, never what they compute.
  ASSERT_EQ(run_quick(c.name, two, 2), 0) << slurp(two.string() + ".err");
  for (const auto& e : fs::directory_iterator(one)) {
    if (e.path().extension() != ".csv") continue;
    const fs::path other = two / e.path().filename();
    ASSERT_TRUE(fs::exists(other)) << other;
    EXPECT_EQ(slurp(e.path()), slurp(other)) << c.name << ": " << e.path().filename() << " depends on --threads";
  }
}

// Known closed-form facts the quick runs must already show.
TEST(S2SmokeFacts, QuickNumbersHaveTheExpectedSizes) {
  ScratchDir scratch;
  const fs::path conv = scratch.path() / "convergence", samp = scratch.path() / "sampling";
  ASSERT_EQ(run_quick("convergence", conv, 2), 0) << slurp(conv.string() + ".err");
  ASSERT_EQ(run_quick("sampling", samp, 2), 0) << slurp(samp.string() + ".err");
  std::map<std::string, double> v;
  for (const fs::path& d : {conv, samp})
    for (const auto& e : cwm::study::read_summary(CsvTable::read(d / "summary.csv"))) {
      double x = 0;
      if (cwm::study::parse_double(e.value, x)) v[e.key] = x;
    }
  // Palindromic presets are second order, BABO (a Lie splitting of Verlet and O) first order.
  EXPECT_NEAR(v.at("baoab_order"), 2.0, 0.1);
  EXPECT_NEAR(v.at("obabo_order"), 2.0, 0.1);
  EXPECT_NEAR(v.at("babo_order"), 1.0, 0.15);
  // The linear-map analysis: closed forms = Lyapunov solution to rounding.
  EXPECT_LT(v.at("closed_form_vs_lyapunov"), 1e-12);
  EXPECT_NEAR(v.at("flat_seed_x2_exact_max"), 2.0 / 3.0, 1e-12);  // force x 1.5: <x^2> = kT / (1.5 omega^2)
}

// Each world model runs at its own beta where the sweep resolves its own curl, else at
// wm_beta_scale times it, and the results say which. With --wm-resolved-turn 1 the quick sweep
// (finest h 2^-5) resolves torch-d32's curl (about 7 per unit time) but not the default's (about 1e4).
TEST(S2SmokeFacts, ConvergenceRunsEachWorldModelAtTheBetaItsOwnCurlAllows) {
  ScratchDir scratch;
  const fs::path conv = scratch.path() / "convergence_beta";
  ASSERT_EQ(run(study_binary("convergence").string() + " --quick --threads 2 --models default,torch-d32 --wm-resolved-turn 1" +
                " --out-dir '" + conv.string() + "' >'" + conv.string() + ".out' 2>'" + conv.string() + ".err' </dev/null"),
            0)
      << slurp(conv.string() + ".err");
  const CsvTable summary = CsvTable::read(conv / "summary.csv");
  std::map<std::string, double> v;
  for (const auto& e : cwm::study::read_summary(summary)) {
    double x = 0;
    if (cwm::study::parse_double(e.value, x)) v[e.key] = x;
  }
  const double scale = v.at("wm_beta_scale"), turn = v.at("wm_resolved_turn"), h_finest = std::ldexp(1.0, -int(v.at("wm_k_max")));
  EXPECT_EQ(turn, 1.0);
  for (const std::string& suffix : {std::string(""), std::string("_torch_d32")}) {
    const double rate = v.at("wm_own_curl_rate" + suffix), mult = v.at("wm_beta_multiplier" + suffix);
    // The rule, and beta = multiplier x the model's own beta (0.1 for both shipped models).
    EXPECT_EQ(mult, rate * h_finest <= turn ? 1.0 : scale) << suffix;
    EXPECT_NEAR(v.at("wm_beta_curl" + suffix), 0.1 * mult, 1e-15) << suffix;
  }
  EXPECT_EQ(v.at("wm_beta_multiplier"), scale);           // the default's curl is not resolved
  EXPECT_EQ(v.at("wm_beta_multiplier_torch_d32"), 1.0);   // torch-d32 runs at its own beta
  // Every CSV header says which beta each model ran at.
  for (const std::string f : {"summary.csv", "errors.csv", "table_models.csv"}) {
    const CsvTable t = CsvTable::read(conv / f);
    ASSERT_TRUE(t.has_meta("wm_beta_curl")) << f;
    EXPECT_NE(t.meta("wm_beta_curl").find("torch-d32 0.1 (own)"), std::string::npos) << f << ": " << t.meta("wm_beta_curl");
    EXPECT_NE(t.meta("wm_beta_curl").find("default 1e-04 (0.001 x own)"), std::string::npos) << f << ": " << t.meta("wm_beta_curl");
  }
}

INSTANTIATE_TEST_SUITE_P(Studies, S2Smoke, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<StudyCase>& i) { return i.param.name; });

}  // namespace
