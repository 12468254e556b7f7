// `mpirun -n R cwm train --reduction per-sample` (issue 17 part 3): a two-epoch training on
// R = 1, 2 and 3 ranks writes the same bytes (weights, checkpoint, per-epoch log without its
// wall-clock column) as the single process; a run checkpointed on 3 ranks resumes on 2 to the
// same bytes; the batched reduction on more than one rank is refused with one line. Built only
// with MPI (CWM_MPI; without it there is no mpirun to test and no test is registered).
#include <gtest/gtest.h>

#if CWM_WITH_MPI
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "support/run.hpp"
#include "support/training_fixture.hpp"

namespace cwm::test {
namespace {


class CliTrainRanks : public ::testing::Test {
 protected:
  Scratch s{"cli_train_ranks_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name())};
  void SetUp() override {
    // The test machines run as root; Open MPI refuses that unless told.
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    std::ofstream(s / "config.json") << kSmallConfigJson;
    const auto r = run_cwm("make-data --teacher 'hyperbolic-drive:alpha=0.5+harmonic:omega=2+multiplane-curl:s=2' --config " +
                               (s / "config.json") + " --sequences 20 --length 5 --seed 2 --jump-probability 0.05 --out " +
                               (s / "data.safetensors"),
                           s.dir);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  // Batches of 7 of 20 sequences: no rank count above 1 divides a batch evenly.
  std::string train_args(const std::string& out, int epochs, const std::string& reduction = "per-sample") const {
    return "train --data " + (s / "data.safetensors") + " --config " + (s / "config.json") + " --epochs " + std::to_string(epochs) +
           " --batch 7 --lr 0.01 --seed 5 --reduction " + reduction + " --quiet --out " + (s / out);
  }
  RunResult on_ranks(int R, const std::string& args) const {
    return run_command("mpirun --oversubscribe -n " + std::to_string(R) + " " + cwm_binary() + " " + args, s.dir);
  }
  std::vector<std::string> log_rows(const std::string& stem) const {
    std::vector<std::string> rows = lines(s / (stem + ".train.csv"));
    for (std::string& r : rows)
      if (!r.empty() && r[0] != '#' && r.find("seconds") == std::string::npos) r = without_seconds(r);
    return rows;
  }
};

TEST_F(CliTrainRanks, TwoEpochsAreTheSameBytesOnOneTwoAndThreeRanks) {
  const auto single = run_cwm(train_args("w.safetensors", 2), s.dir);
  ASSERT_EQ(single.code, 0) << single.err;
  for (int R = 1; R <= 3; ++R) {
    const std::string stem = std::string("w").append(std::to_string(R));
    const auto r = on_ranks(R, train_args(stem + ".safetensors", 2));
    ASSERT_EQ(r.code, 0) << "R = " << R << ": " << r.err;
    EXPECT_TRUE(slurp(s / (stem + ".safetensors")) == slurp(s / "w.safetensors")) << "weights, R = " << R;
    EXPECT_TRUE(slurp(s / (stem + ".ckpt.safetensors")) == slurp(s / "w.ckpt.safetensors")) << "checkpoint, R = " << R;
    EXPECT_EQ(log_rows(stem), log_rows("w")) << "log, R = " << R;
  }
}

TEST_F(CliTrainRanks, ResumesOnAnotherRankCount) {
  ASSERT_EQ(run_cwm(train_args("full.safetensors", 2), s.dir).code, 0);
  ASSERT_EQ(on_ranks(3, train_args("part.safetensors", 1)).code, 0);
  const auto r = on_ranks(2, train_args("part.safetensors", 2) + " --resume " + (s / "part.ckpt.safetensors"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(slurp(s / "part.safetensors") == slurp(s / "full.safetensors"));
}

TEST_F(CliTrainRanks, RefusesTheBatchedReductionOnSeveralRanks) {
  const auto r = on_ranks(2, train_args("bad.safetensors", 1, "batched"));
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("needs --reduction per-sample"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(s / "bad.safetensors"));
  EXPECT_FALSE(std::filesystem::exists(s / "bad.ckpt.safetensors"));
}

}  // namespace
}  // namespace cwm::test
#endif
