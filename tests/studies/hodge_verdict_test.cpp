// The hodge study's verdict table (issue 14): the design's Hodge bands (common/hodge_verdict.hpp),
// and the quick runs of `hodge` and `hodge_fit`: one verdict row per listed model, each verdict
// the bands' verdict on the row's own numbers, and the fit columns exactly hodge_fit's numbers
// for the same model (the same fit at the same points), so the table sets the two studies'
// findings side by side rather than a second estimate.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>

#include "common/csv.hpp"
#include "common/hodge_verdict.hpp"
#include "common/model_outputs.hpp"
#include "common/summary.hpp"
#include "studies/study_test_support.hpp"

namespace cwm::study {
namespace {
namespace fs = std::filesystem;
using testing::ScratchDir;
using testing::slurp;

TEST(HodgeVerdict, DesignBands) {
  // Inside every band, and on its edges.
  EXPECT_TRUE(hodge_verdict(0.75, 0.2, 0.0).healthy);
  EXPECT_TRUE(hodge_verdict(0.6, 0.1, 0.1).healthy);
  EXPECT_TRUE(hodge_verdict(0.9, 0.3, 0.0).healthy);
  EXPECT_EQ(hodge_verdict(0.75, 0.2, 0.0).reason, "all in band");
  EXPECT_EQ(hodge_verdict(0.75, 0.2, 0.0).word(), "healthy");
  // Each band on its own, and the reasons name every failure.
  const HodgeVerdict low = hodge_verdict(0.46, 0.61, 0.68);
  EXPECT_FALSE(low.healthy);
  EXPECT_EQ(low.word(), "unhealthy");
  EXPECT_EQ(low.reason, "conservative 0.46 < 0.6; solenoidal 0.61 > 0.3; harmonic 0.68 > 0.1");
  EXPECT_FALSE(hodge_verdict(0.95, 0.2, 0.0).healthy);
  EXPECT_FALSE(hodge_verdict(0.75, 0.05, 0.0).healthy);
  EXPECT_FALSE(hodge_verdict(0.75, 0.2, 0.11).healthy);
  EXPECT_FALSE(hodge_verdict(std::nan(""), 0.2, 0.0).healthy);
  EXPECT_EQ(hodge_verdict(0.75, std::nan(""), 0.0).reason, "solenoidal is NaN");
  // Other bands.
  HodgeBands b;
  b.harmonic_max = 1;
  EXPECT_TRUE(hodge_verdict(0.75, 0.2, 0.5, b).healthy);
}

TEST(HodgeVerdict, FitSettingsAreHodgeFitsLargestBasis) {
  EXPECT_EQ(model_fit_bases(false).back(), (std::pair<int, int>{2, 1}));
  EXPECT_EQ(model_fit_bases(true).back(), (std::pair<int, int>{1, 1}));
  const fits::HodgeFitOptions o = model_fit_options(2, 1, 3000, 42);
  EXPECT_EQ(o.phi_degree, 2);
  EXPECT_EQ(o.curl_degree, 1);
  EXPECT_EQ(o.samples, 3000);
  EXPECT_EQ(o.seed, 42u);
}

fs::path study_executable(const std::string& name) { return fs::path(CWM_BINARY_DIR) / "studies" / name; }

int run_quick(const std::string& study, const fs::path& dir) {
  std::ostringstream cmd;
  cmd << '\'' << study_executable(study).string() << "' --quick --out-dir '" << dir.string() << "' --threads 2 >'"
      << dir.string() << ".log' 2>&1";
  const int status = std::system(cmd.str().c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

double number(const CsvTable& t, size_t row, const std::string& col) {
  double v = 0;
  EXPECT_TRUE(parse_double(t.cell(row, col), v)) << col << " = " << t.cell(row, col);
  return v;
}

TEST(HodgeVerdictTable, OneRowPerModelWithBothVerdictsAndHodgeFitsNumbers) {
  ASSERT_TRUE(fs::exists(study_executable("hodge")) && fs::exists(study_executable("hodge_fit")));
  ScratchDir scratch;
  const fs::path hodge = scratch.path() / "hodge", fit = scratch.path() / "hodge_fit";
  ASSERT_EQ(run_quick("hodge", hodge), 0) << slurp(hodge.string() + ".log");
  ASSERT_EQ(run_quick("hodge_fit", fit), 0) << slurp(fit.string() + ".log");

  std::map<std::string, std::string> h, f;
  for (const auto& e : read_summary(CsvTable::read(hodge / "summary.csv"))) h[e.key] = e.value;
  for (const auto& e : read_summary(CsvTable::read(fit / "summary.csv"))) f[e.key] = e.value;
  auto value = [](const std::map<std::string, std::string>& s, const std::string& key) {
    double v = std::nan("");
    const auto it = s.find(key);
    EXPECT_TRUE(it != s.end()) << "no summary key " << key;
    if (it != s.end()) {
      EXPECT_TRUE(parse_double(it->second, v)) << key;
    }
    return v;
  };

  const CsvTable t = CsvTable::read(hodge / "table_verdict.csv");
  const std::vector<StudyModel> models = listed_models();
  ASSERT_GE(models.size(), 2u);
  ASSERT_EQ(t.rows(), models.size());
  int certified_unhealthy = 0;
  for (size_t r = 0; r < models.size(); ++r) {
    const StudyModel& m = models[r];
    EXPECT_EQ(t.cell(r, "model"), m.name);
    // The reference's verdict is the bands' verdict on its ratios, which are the summary's.
    const double c = number(t, r, "reference: conservative"), s = number(t, r, "reference: solenoidal"),
                 hm = number(t, r, "reference: harmonic");
    EXPECT_EQ(c, value(h, model_name_of(m, "conservative_mean")));
    EXPECT_EQ(s, value(h, model_name_of(m, "solenoidal_mean")));
    EXPECT_EQ(hm, value(h, model_name_of(m, "harmonic_max")));
    const HodgeVerdict ref = hodge_verdict(c, s, hm);
    EXPECT_EQ(t.cell(r, "reference verdict"), ref.word()) << m.name;
    EXPECT_EQ(value(h, model_name_of(m, "reference_healthy")), ref.healthy ? 1.0 : 0.0);
    // The reference diagnostic's harmonic ratio is rounding on every model (REFERENCE.md 7.3).
    EXPECT_LT(hm, 1e-13) << m.name;
    // hodge_fit's verdict: its own numbers for this model (same fit, same points).
    const double fc = number(t, r, "fit: conservative"), fs_ = number(t, r, "fit: solenoidal"),
                 fr = number(t, r, "fit: residual"), d = number(t, r, "defect");
    EXPECT_EQ(fc, value(f, model_name_of(m, "model_force_conservative"))) << m.name;
    EXPECT_EQ(fs_, value(f, model_name_of(m, "model_force_solenoidal"))) << m.name;
    EXPECT_EQ(fr, value(f, model_name_of(m, "model_force_residual"))) << m.name;
    EXPECT_EQ(d, value(f, model_name_of(m, "defect"))) << m.name;
    const HodgeVerdict fitv = hodge_verdict(fc, fs_, fr);
    EXPECT_EQ(t.cell(r, "hodge_fit verdict"), fitv.word()) << m.name;
    EXPECT_GT(d, 0.0);
    // The exact conservative force is the gradient of Phi_eff: its defect against the Jet
    // gradient is rounding, where the direct heads' is O(1).
    EXPECT_LT(value(f, model_name_of(m, "defect_exact_max_chart")), 1e-9) << m.name;
    certified_unhealthy += ref.healthy && !fitv.healthy;
  }
  EXPECT_EQ(value(h, "certified_unhealthy"), double(certified_unhealthy));
  EXPECT_EQ(value(h, "models"), double(models.size()));
}

}  // namespace
}  // namespace cwm::study
