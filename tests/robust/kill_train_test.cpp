// `cwm train` killed (SIGKILL) at seeded random moments, then resumed until it finishes: after
// every kill the checkpoint, the per-epoch log and the weights are each absent or complete, and
// the run that went through the kills ends with the same weight and checkpoint bytes and the same
// log rows (but the wall-clock column) as an uninterrupted run.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "io/safetensors.hpp"
#include "robust/kill_support.hpp"
#include "support/run.hpp"
#include "support/training_fixture.hpp"
#include "train/checkpoint.hpp"

namespace cwm::test {
namespace {
namespace fs = std::filesystem;

const char* kConfig =
    R"({"latent_dim": 4, "action_dim": 2, "num_charts": 3, "d_model": 8, "dt": 0.01, "gamma_friction": 1.0,
        "T_c": 0.1, "alpha_potential": 0.5, "beta_curl": 0.1, "gamma_risk": 0.01, "use_boris": true,
        "use_jump": true, "n_refine_steps": 3, "jump_beta": 1.0, "min_length": 0.03})";

// The log is complete: a header, then rows of the header's width for epochs 0, 1, 2, ... each on
// a line of its own (the file ends with a newline).
void expect_complete_log(const std::string& path) {
  const std::string text = slurp(path);
  ASSERT_FALSE(text.empty()) << path;
  EXPECT_EQ(text.back(), '\n') << "partial last line in " << path;
  const auto rows = lines(path);
  const auto width = std::count(rows[0].begin(), rows[0].end(), ',');
  for (size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(std::count(rows[i].begin(), rows[i].end(), ','), width) << path << " row " << i << ": " << rows[i];
    EXPECT_EQ(rows[i].substr(0, rows[i].find(',')), std::to_string(i - 1)) << path << " row " << i;
  }
}

TEST(KillTrain, EveryKillLeavesCompleteFilesAndResumingEndsBitIdentical) {
  Scratch s("kill_train");
  std::ofstream(s / "config.json") << kConfig;
  ASSERT_EQ(run_cwm("make-data --teacher 'hyperbolic-drive:alpha=0.5+harmonic:omega=2+multiplane-curl:s=2' --config " +
                        (s / "config.json") + " --sequences 32 --length 5 --seed 2 --jump-probability 0.05 --out " +
                        (s / "data.safetensors"),
                    s.dir)
                .code,
            0);
  const std::string base = cwm_binary() + " train --data " + (s / "data.safetensors") + " --config " + (s / "config.json") +
                           " --epochs 40 --batch 8 --lr 0.01 --seed 5 --no-progress --out ";
  const double full_seconds = seconds_to_run(base + (s / "full.safetensors"));
  ASSERT_GT(full_seconds, 0);

  const std::set<std::string> files = {"config.json", "data.safetensors", "full.safetensors", "full.ckpt.safetensors",
                                       "full.train.csv", "part.safetensors", "part.ckpt.safetensors", "part.train.csv",
                                       "stdout.txt", "stderr.txt"};
  const std::string part = base + (s / "part.safetensors");
  auto command = [&] { return part + (fs::exists(s / "part.ckpt.safetensors") ? " --resume " + (s / "part.ckpt.safetensors") : ""); };
  int killed = 0;
  std::string reached;  // the checkpoint's epoch after each kill
  for (std::uint64_t k = 0; k < 12; ++k) {
    killed += run_and_kill_after(command(), full_seconds * kill_fraction(18, k));
    EXPECT_TRUE(unexpected_entries(s.dir, files).empty());
    if (fs::exists(s / "part.ckpt.safetensors")) {
      EXPECT_NO_THROW(reached += " " + std::to_string(train::load_checkpoint(s / "part.ckpt.safetensors").state.epochs_done));
    }
    if (fs::exists(s / "part.train.csv")) expect_complete_log(s / "part.train.csv");
    if (fs::exists(s / "part.safetensors")) {
      EXPECT_NO_THROW(io::read(s / "part.safetensors"));
    }
  }
  EXPECT_GT(killed, 0) << "no run was still going when its kill came";
  std::printf("train kills: %d of 12 runs killed; checkpoint epochs after each:%s\n", killed, reached.c_str());
  ASSERT_EQ(std::system((command() + " >/dev/null 2>&1").c_str()), 0);

  EXPECT_TRUE(slurp(s / "full.safetensors") == slurp(s / "part.safetensors")) << "final weights differ";
  EXPECT_TRUE(slurp(s / "full.ckpt.safetensors") == slurp(s / "part.ckpt.safetensors")) << "final checkpoints differ";
  const auto a = lines(s / "full.train.csv"), b = lines(s / "part.train.csv");
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a[0], b[0]);
  for (size_t i = 1; i < a.size(); ++i) EXPECT_EQ(without_seconds(a[i]), without_seconds(b[i])) << "log row " << i;
}

// A learning rate that drives the training to NaN/Inf after some good epochs (1e30 here: the
// weights grow by ~lr a step until the gradient overflows) stops the run with one line naming
// the epoch and the last checkpoint, writes no weights, and leaves the checkpoint and log of the
// last good epoch N: byte for byte what a run of N epochs leaves (the log but its clock column).
TEST(TrainNonFinite, HugeLearningRateStopsCleanlyAndKeepsTheLastGoodCheckpoint) {
  Scratch s("train_non_finite");
  std::ofstream(s / "config.json") << kConfig;
  ASSERT_EQ(run_cwm("make-data --teacher 'hyperbolic-drive:alpha=0.5+harmonic:omega=2+multiplane-curl:s=2' --config " +
                        (s / "config.json") + " --sequences 16 --length 5 --seed 2 --out " + (s / "data.safetensors"),
                    s.dir)
                .code,
            0);
  const std::string args = "train --data " + (s / "data.safetensors") + " --config " + (s / "config.json") +
                           " --batch 8 --seed 5 --lr 1e30 --out ";
  const auto r = run_cwm(args + (s / "d.safetensors") + " --epochs 12", s.dir);
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(r.err_lines(), 1) << r.err;
  EXPECT_NE(r.err.find("non-finite"), std::string::npos) << r.err;
  const std::string said = "the last checkpoint is epoch ";
  const size_t at = r.err.find(said);
  ASSERT_NE(at, std::string::npos) << r.err;
  const int good = std::stoi(r.err.substr(at + said.size()));
  ASSERT_GE(good, 1) << "the run should diverge after some good epochs: " << r.err;
  EXPECT_FALSE(fs::exists(s / "d.safetensors")) << "no weights from a run that diverged";
  EXPECT_EQ(train::load_checkpoint(s / "d.ckpt.safetensors").state.epochs_done, good);

  ASSERT_EQ(run_cwm(args + (s / "g.safetensors") + " --epochs " + std::to_string(good), s.dir).code, 0);
  EXPECT_TRUE(slurp(s / "d.ckpt.safetensors") == slurp(s / "g.ckpt.safetensors")) << "the last good checkpoint differs";
  const auto a = lines(s / "d.train.csv"), b = lines(s / "g.train.csv");
  ASSERT_EQ(a.size(), b.size()) << "the log holds exactly the good epochs";
  for (size_t i = 1; i < a.size(); ++i) EXPECT_EQ(without_seconds(a[i]), without_seconds(b[i])) << "log row " << i;
  EXPECT_TRUE(unexpected_entries(s.dir, {"config.json", "data.safetensors", "d.ckpt.safetensors", "d.train.csv", "g.safetensors",
                                         "g.ckpt.safetensors", "g.train.csv", "stdout.txt", "stderr.txt"})
                  .empty());
}

}  // namespace
}  // namespace cwm::test
