// Smoke test of the learned_curl study. It needs a training sweep to read, so it makes a tiny one
// with the real tools (cwm make-data, cwm train --eval-every: two configs, three short runs of a
// d_model-8 model) and a PyTorch-format log whose last |T| line is at the sweep's last step; then
// the study runs with --quick on it, writes every file, its headline numbers are finite (or NaN
// where the summary says when), its output does not depend on --threads, and the scan obeys what
// follows from the algebra alone. Bad input (no manifest, a malformed eval log) is one line on
// stderr, a nonzero exit and no file in the output directory.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "common/csv.hpp"
#include "common/summary.hpp"
#include "studies/study_test_support.hpp"

namespace cwm::study {
namespace {
namespace fs = std::filesystem;
using testing::ScratchDir;
using testing::slurp;
using testing::spit;

const fs::path kBinary = CWM_BINARY_DIR, kSource = CWM_SOURCE_DIR;

int run(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The tiny sweep, made once for every test of this file.
class LearnedCurlSmoke : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("cwm-learned-curl-smoke-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "runs");
    std::ifstream in(kSource / "results/model/default.config.json");
    nlohmann::json c = nlohmann::json::parse(in);
    c["d_model"] = 8;
    spit(dir_ / "tiny.config.json", c.dump());
    // Commands built with an ostringstream: GCC 12 warns falsely (-Wrestrict) on "'" + std::string.
    const std::string cwm = (kBinary / "lib/cwm").string(), config = (dir_ / "tiny.config.json").string(),
                      data = (dir_ / "data.safetensors").string();
    std::ostringstream make;
    make << '\'' << cwm << "' make-data --teacher 'hyperbolic-drive:alpha=0.5+harmonic:omega=2+multiplane-curl:s=2' --config '"
         << config << "' --sequences 32 --length 3 --seed 5 --quiet --out '" << data << '\'';
    ASSERT_EQ(run(make.str()), 0);
    std::string manifest = "run,config,d_model,rotation,temperature,w_curl,seed,epochs,steps,eval_every,weights\n";
    const std::vector<std::pair<std::string, int>> runs = {{"tiny-ref", 1}, {"tiny-ref", 2}, {"tiny-cmp", 1}};
    for (const auto& [name_of_config, seed] : runs) {
      const std::string name = name_of_config + "-s" + std::to_string(seed), r = (dir_ / "runs" / name).string();
      std::ostringstream train;
      train << '\'' << cwm << "' train --data '" << data << "' --config '" << config
            << "' --mode rollout --epochs 1 --batch 8 --lr 0.003 --clip 1 --seed " << seed << " --eval-every 2 --eval-log '"
            << r << ".eval.csv' --log '" << r << ".train.csv' --out '" << (dir_ / (name + ".safetensors")).string()
            << "' > /dev/null";
      ASSERT_EQ(run(train.str()), 0);
      manifest += name + "," + name_of_config + ",8,boris-reference,0.1,0," + std::to_string(seed) + ",1,4,2,\n";
    }
    spit(dir_ / "runs" / "manifest.csv", manifest);
    spit(dir_ / "torch.log", "step    0  |T|_F median 1e-06 max 2e-06  (0 s)\n  step 0 loss 1.4\n  step 2 loss 1.2\n"
                             "step    4  |T|_F median 1e-05 max 3e-05  (9 s)\n");
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  // The study with --quick on `runs`, into `out`; returns the exit status (output in out.log).
  static int study(const fs::path& runs, const fs::path& out, int threads) {
    std::ostringstream cmd;
    cmd << '\'' << (kBinary / "studies/learned_curl").string() << "' --quick --runs-dir '" << runs.string()
        << "' --torch-log '" << (dir_ / "torch.log").string()
        << "' --reference-config tiny-ref --compare-config tiny-cmp --out-dir '" << out.string() << "' --threads "
        << threads << " >'" << out.string() << ".log' 2>'" << out.string() << ".err'";
    return run(cmd.str());
  }

  static fs::path dir_;
};
fs::path LearnedCurlSmoke::dir_;

TEST_F(LearnedCurlSmoke, QuickRunWritesFilesWithFiniteHeadlinesIndependentOfThreads) {
  ScratchDir scratch;
  const fs::path one = scratch.path() / "t1", two = scratch.path() / "t2";
  ASSERT_EQ(study(dir_ / "runs", one, 1), 0) << slurp(one.string() + ".err");
  ASSERT_EQ(study(dir_ / "runs", two, 2), 0) << slurp(two.string() + ".err");
  const std::vector<std::string> csvs = {"training.csv", "training_by_config.csv", "configs.csv", "table_configs.csv",
                                         "scan.csv",     "models.csv",             "torch_log.csv"};
  const std::vector<std::string> figures = {"curl_median_vs_step", "curl_median_tiny_ref", "curl_median_tiny_cmp",
                                            "angle_vs_step",       "ratio_vs_step",        "friction_vs_step",
                                            "geodesic_vs_step",    "loss_terms_tiny_ref",  "torch_vs_cwm_d32",
                                            "scan_geodesic_torch_d32", "scan_terms_torch_d32", "scan_rotation_torch_d32"};
  std::vector<std::string> files = csvs;
  files.push_back("summary.csv");
  for (const auto& f : figures) files.push_back(f + ".png"), files.push_back(f + ".svg");
  for (const auto& f : files) {
    ASSERT_TRUE(fs::exists(one / f)) << f << " was not written";
    EXPECT_GT(fs::file_size(one / f), 0u) << f;
  }
  for (const auto& f : csvs) {
    const CsvTable t = CsvTable::read(one / f);
    EXPECT_EQ(t.meta("study"), "learned_curl") << f;
    EXPECT_EQ(t.meta("quick"), "true") << f;
    EXPECT_GT(t.rows(), 0u) << f;
    EXPECT_EQ(slurp(one / f), slurp(two / f)) << f << " depends on --threads";
  }
  EXPECT_EQ(slurp(one / "summary.csv"), slurp(two / "summary.csv"));
  const std::vector<SummaryEntry> summary = read_summary(CsvTable::read(one / "summary.csv"));
  for (const auto& e : summary) {
    double v = 0;
    if (!parse_double(e.value, v)) continue;  // the text answers (config names)
    if (e.description.find("nan when") == std::string::npos) {
      EXPECT_TRUE(std::isfinite(v)) << e.key << " = " << e.value;
    }
  }
  for (const std::string key : {"teacher_t_q50", "tiny_ref_final_t_median", "tiny_ref_geodesic_cost", "configs_grown",
                                "torch_d32_boris_reference_curl_gain", "torch_d32_cayley_best_s", "compare_step",
                                "cwm_compare_t_median", "torch_log_t_median", "data_fingerprint_matches"})
    EXPECT_TRUE(std::any_of(summary.begin(), summary.end(), [&](const SummaryEntry& s) { return s.key == key; })) << key;
}

// What holds whatever the weights: at s = 0 nothing rotates, so every variant gives the same
// loss; Cayley and exp keep |p| at every s; the reference config's geodesic cost is 0.
TEST_F(LearnedCurlSmoke, ScanObeysTheAlgebra) {
  ScratchDir scratch;
  const fs::path out = scratch.path() / "o";
  ASSERT_EQ(study(dir_ / "runs", out, 1), 0) << slurp(out.string() + ".err");
  const CsvTable scan = CsvTable::read(out / "scan.csv");
  const CsvTable at0 = scan.where("s", "0");
  ASSERT_EQ(at0.rows(), 3u);
  for (const std::string col : {"geodesic", "total", "curl_T_q50"}) {
    const std::vector<double> v = at0.numbers(col);
    EXPECT_EQ(v[0], v[1]) << col;
    EXPECT_EQ(v[0], v[2]) << col;
  }
  EXPECT_EQ(at0.numbers("curl_T_max")[0], 0.0);
  for (const std::string rot : {"cayley", "exp"}) {
    const CsvTable r = scan.where("rotation", rot);
    for (double x : r.numbers("curl_ratio_min")) EXPECT_NEAR(x, 1.0, 1e-12) << rot;
    for (double x : r.numbers("curl_ratio_max")) EXPECT_NEAR(x, 1.0, 1e-12) << rot;
  }
  for (const auto& e : read_summary(CsvTable::read(out / "summary.csv")))
    if (e.key == "tiny_ref_geodesic_cost") {
      EXPECT_EQ(e.value, "0");
    }
}

TEST_F(LearnedCurlSmoke, BadInputIsOneLineAndLeavesNoFiles) {
  ScratchDir scratch;
  const fs::path missing = scratch.path() / "missing";
  EXPECT_NE(study(scratch.path() / "no-such-runs", missing, 1), 0);
  // Corrupt one eval log of a copy of the sweep.
  const fs::path bad_runs = scratch.path() / "bad-runs", bad = scratch.path() / "bad";
  fs::copy(dir_ / "runs", bad_runs);
  std::string log = slurp(bad_runs / "tiny-ref-s2.eval.csv");
  log += "not,a,row\n";
  spit(bad_runs / "tiny-ref-s2.eval.csv", log);
  EXPECT_NE(study(bad_runs, bad, 1), 0);
  for (const fs::path& o : {missing, bad}) {
    const std::string err = slurp(o.string() + ".err");
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_NE(err.find("learned_curl"), std::string::npos) << err;
    if (fs::exists(o)) {
      EXPECT_TRUE(fs::is_empty(o)) << o;
    }
  }
}

}  // namespace
}  // namespace cwm::study
