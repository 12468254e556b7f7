// Data-parallel Phase-2 training in one process (train/trainer.hpp with TrainOptions.shard):
// R = 2 and 3 ranks simulated as threads with an in-process exchange train the same weights, bit
// for bit, as one rank with the per-sample reduction, and only rank 0 writes the log and the
// checkpoint; more than one rank with the batched reduction is refused. (With MPI,
// cli_train_ranks_test runs the same through mpirun.)
#include <gtest/gtest.h>

#include <filesystem>

#include "support/in_process_shards.hpp"
#include "support/training_fixture.hpp"
#include "train/trainer.hpp"

namespace cwm::test {
namespace {

namespace fs = std::filesystem;

TEST(TrainRanks, EveryRankCountTrainsTheSameWeights) {
  const data::LatentDataset ds = teacher_data(15, 5, 0.05);
  const ModelConfig c = small_config();
  train::TrainOptions o;
  o.epochs = 2, o.batch = 7, o.seed = 3, o.adam.lr = 0.01, o.eval_sequences = 4;
  o.reduction = GradientReduction::PerSample;
  const std::vector<std::byte> one = weights_bytes(train::train_world_model(c, init_params(c, 3), ds, o, nullptr).params, c);
  const fs::path dir = fs::path(CWM_BINARY_DIR) / "test-scratch" / "train_ranks";
  for (int R = 2; R <= 3; ++R) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::vector<std::vector<std::byte>> w(static_cast<size_t>(R));
    run_on_shards(R, [&](const Shard& s) {
      train::TrainOptions mine = o;
      mine.shard = s;
      mine.log_path = (dir / "log.csv").string(), mine.checkpoint_path = (dir / "ckpt.safetensors").string();
      w[size_t(s.rank)] = weights_bytes(train::train_world_model(c, init_params(c, 3), ds, mine, nullptr).params, c);
    });
    for (int r = 0; r < R; ++r) EXPECT_TRUE(w[size_t(r)] == one) << "R = " << R << ", rank " << r;
    EXPECT_EQ(lines((dir / "log.csv").string()).size(), 4u);  // header, epochs 0, 1, 2
    size_t files = 0;
    for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
    EXPECT_EQ(files, 2u);  // the one log and the one checkpoint, written by rank 0
  }
  fs::remove_all(dir);
}

TEST(TrainRanks, RefusesTheBatchedReductionOnSeveralRanksAndPerSampleDiffusion) {
  const data::LatentDataset ds = teacher_data(4, 4, 0.0);
  const ModelConfig c = small_config();
  train::TrainOptions o;
  o.shard.size = 2;
  EXPECT_THROW(train::train_world_model(c, init_params(c, 1), ds, o, nullptr), InputError);
  train::TrainOptions d;
  d.mode = train::TrainMode::Diffusion, d.reduction = GradientReduction::PerSample;
  EXPECT_THROW(train::train_world_model(c, init_params(c, 1), ds, d, nullptr), InputError);
}

}  // namespace
}  // namespace cwm::test
