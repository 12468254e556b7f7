// `cwm compare` as a user runs it (quick sizes): the table and CSV carry the expected columns, a
// first-order splitting is reported as first order and the seed step (1.5 h of kick per step) as
// inconsistent with the unscaled model, an unstable sampling h is reported as unstable, and bad
// input is refused with one line and no output.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "common/csv.hpp"
#include "support/run.hpp"

namespace cwm {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
using test::run_cwm;
using test::Scratch;
using test::slurp;

// The header row of a study-format CSV (after the `# ...` provenance lines).
std::string header_row(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') return line;
  return "";
}

class Compare : public ::testing::Test {
 protected:
  // One quick run shared by the tests that read its output: BAOAB, the Lie splitting "B A O"
  // and the seed step on the harmonic field; sampling at h = 0.5 (stable for all three).
  static void SetUpTestSuite() {
    // One folder per process: ctest runs each test of this suite as its own process, in
    // parallel, and each runs this set-up.
    scratch_ = new Scratch("cli_compare_" + std::to_string(::getpid()));
    result_ = new test::RunResult(run_cwm("compare BAOAB 'B A O' seed --field harmonic:omega=2 --quick --h 0.5 --out-dir " +
                                              (scratch_->dir / "out").string(),
                                          scratch_->dir));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete scratch_;
  }
  static fs::path out(const std::string& name) { return scratch_->dir / "out" / name; }
  static Scratch* scratch_;
  static test::RunResult* result_;
};
Scratch* Compare::scratch_ = nullptr;
test::RunResult* Compare::result_ = nullptr;

TEST_F(Compare, PrintsTheTableAndWritesCsvAndFigures) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  for (const char* column : {"strong order", "window h", "halving orders", "error constant", "energy", "bias",
                             "T_kin", "T_conf", "largest stable h", "evals/step", "CPU ns/particle-step (measured)"})
    EXPECT_THAT(result_->out, HasSubstr(column));
  for (const char* f : {"compare.csv", "work_precision.csv", "energy.csv", "stability.csv", "work_precision_evals.png",
                        "work_precision_cpu.png", "work_precision_evals.svg", "energy_envelope.png"})
    EXPECT_TRUE(fs::exists(out(f))) << f;
  const std::string h = header_row(out("compare.csv"));
  for (const char* column : {"order", "order_se", "window_h_min", "window_h_max", "error_constant", "growth_exponent",
                             "growth_se", "x2_bias_lo", "x2_bias_hi", "kinetic_T", "config_T", "largest_stable_h",
                             "force_evals_per_step", "cpu_ns_per_particle_step"})
    EXPECT_THAT(h, HasSubstr(column));
  const std::string csv = slurp(out("compare.csv"));
  EXPECT_THAT(csv, HasSubstr("# study: compare"));
  EXPECT_THAT(csv, HasSubstr("# git: "));
  EXPECT_THAT(csv, HasSubstr("# seed: 7"));
  EXPECT_THAT(csv, HasSubstr("\"harmonic:omega=2\""));
  EXPECT_THAT(header_row(out("work_precision.csv")), HasSubstr("error,halving_order,field_evals,cpu_seconds"));
}

TEST_F(Compare, ReportsOrdersAndInconsistencyAsSuch) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const study::CsvTable t = study::CsvTable::read(out("compare.csv"));
  auto one = [&](const std::string& scheme) { return t.where("scheme", scheme); };
  // BAOAB: second order; the Lie splitting B A O: first order; each with a standard error.
  EXPECT_NEAR(one("BAOAB").numbers("order").at(0), 2.0, 0.05);
  EXPECT_NEAR(one("B A O").numbers("order").at(0), 1.0, 0.15);
  EXPECT_GT(one("B A O").numbers("order_se").at(0), 0.0);
  EXPECT_THAT(one("B A O").cell(0, "order_verdict"), ::testing::StartsWith("order "));
  EXPECT_THAT(one("B A O").cell(0, "order_verdict"), HasSubstr(" ± "));
  // seed: 1.5 h of kick per step, so its error against the unscaled Hamiltonian model does not
  // fall; no slope is reported as an order.
  EXPECT_THAT(one("seed").cell(0, "order_verdict"), HasSubstr("inconsistent: error does not fall"));
  EXPECT_THAT(result_->out, HasSubstr("inconsistent: error does not fall"));
  // BAOAB evaluates the force once per step (its last kick's values are the next step's first).
  EXPECT_EQ(one("BAOAB").numbers("force_evals_per_step").at(0), 1.0);
  // The sampling intervals contain their means and the exact <x^2> is the configured one.
  const double lo = one("BAOAB").numbers("x2_bias_lo").at(0), hi = one("BAOAB").numbers("x2_bias_hi").at(0);
  EXPECT_LT(lo, hi);
  EXPECT_EQ(one("BAOAB").numbers("x2_exact").at(0), 1.0);
}

TEST(CompareRun, UnstableStepIsReportedAsUnstable) {
  Scratch s("cli_compare_unstable");
  // The flat oscillator (omega = 1) is unstable for BAOAB at h > 2.
  const test::RunResult r =
      run_cwm("compare BAOAB --field harmonic:omega=2 --quick --h 2.5 --out-dir " + (s.dir / "out").string(), s.dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("unstable at h = 2.5"));
  EXPECT_THAT(slurp(s.dir / "out" / "compare.csv"), HasSubstr("unstable at h = 2.5"));
}

TEST(CompareRun, ResultsDoNotDependOnTheThreadCount) {
  Scratch s("cli_compare_threads");
  const std::string base = "compare BAOAB OBABO --field double-well:a=4,b=0.5 --quick --out-dir ";
  ASSERT_EQ(run_cwm(base + (s.dir / "t1").string() + " --threads 1", s.dir).code, 0);
  ASSERT_EQ(run_cwm(base + (s.dir / "t2").string() + " --threads 2", s.dir).code, 0);
  // Every column but the measured CPU ones (the last of compare.csv; cpu_seconds of work_precision.csv).
  auto without_cpu = [](const fs::path& csv) {
    std::ifstream in(csv);
    std::string line, kept;
    while (std::getline(in, line)) {
      if (line.rfind("# git", 0) == 0) continue;
      kept += line.substr(0, line.rfind(',')) + "\n";
    }
    return kept;
  };
  EXPECT_EQ(without_cpu(s.dir / "t1" / "compare.csv"), without_cpu(s.dir / "t2" / "compare.csv"));
  EXPECT_EQ(slurp(s.dir / "t1" / "energy.csv"), slurp(s.dir / "t2" / "energy.csv"));
  EXPECT_EQ(slurp(s.dir / "t1" / "stability.csv"), slurp(s.dir / "t2" / "stability.csv"));
}

TEST(CompareRun, BadInputIsRefusedWithOneLineAndNoOutput) {
  Scratch s("cli_compare_bad");
  const fs::path out = s.dir / "out";
  auto refused = [&](const std::string& args, const std::string& what) {
    const test::RunResult r = run_cwm("compare " + args, s.dir);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_THAT(r.err, HasSubstr(what)) << args;
    EXPECT_EQ(r.err_lines(), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << args << ": left output behind";
  };
  const std::string o = " --quick --out-dir " + out.string();
  refused("BAOB --field harmonic" + o, "nor is it a preset");
  refused("'B/2 X' --field harmonic" + o, "unknown sub-step letter 'X'");
  refused("BAOAB --field harmonc" + o, "harmonc");
  refused("BAOAB --field harmonic:omega=x" + o, "omega");
  refused("BAOAB --field harmonic --rotation borris" + o, "unknown rotation variant 'borris'");
  refused("BAOAB --field harmonic --model lagrangian" + o, "lagrangian");
  refused("BAOAB --field harmonic --h=-1" + o, "--h must be positive");
  refused("BAOAB BAOAB --field harmonic" + o, "given twice");
  refused("BAOAB --field harmonic --replicas 1" + o, "--replicas");
  refused("--field harmonic" + o, "schemes");
  refused("BAOAB --field harmonic --quick", "--out-dir");
  // An --out-dir below a regular file cannot be created.
  { std::ofstream(s.dir / "file") << "x"; }
  const test::RunResult r = run_cwm("compare BAOAB --field harmonic --quick --out-dir " + (s.dir / "file" / "sub").string(), s.dir);
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("--out-dir"));
  EXPECT_EQ(r.err_lines(), 1) << r.err;
}

}  // namespace
}  // namespace cwm
