// Phase-2 training (train/trainer.hpp) on teacher data: the geodesic loss falls well below its
// starting value; a resumed run equals the uninterrupted one bit for bit; centers stay bound and
// frozen; a resumed run with different options is refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "data/teacher.hpp"
#include "integrators/fields/field_spec.hpp"
#include "model/model_io.hpp"
#include "support/training_fixture.hpp"
#include "train/checkpoint.hpp"
#include "train/trainer.hpp"

namespace cwm::test {
namespace {

namespace fs = std::filesystem;

struct Dir {
  fs::path p;
  explicit Dir(const std::string& n) : p(fs::path(CWM_BINARY_DIR) / "test-scratch" / n) {
    fs::remove_all(p);
    fs::create_directories(p);
  }
  ~Dir() { fs::remove_all(p); }
  std::string operator/(const std::string& f) const { return (p / f).string(); }
};

TEST(Train, RolloutModeDrivesTheGeodesicLossWellBelowItsStart) {
  // Jumps off in the data: Phase 2 cannot follow teleports, which would put a floor under the loss.
  const data::LatentDataset ds = teacher_data(128, 9, 0.0);
  const ModelConfig c = small_config();
  train::TrainOptions o;
  o.epochs = 25, o.batch = 16, o.seed = 3, o.adam.lr = 0.01;
  const train::TrainResult r = train::train_world_model(c, init_params(c, 3), ds, o, nullptr);
  ASSERT_TRUE(r.initial);
  ASSERT_EQ(r.epochs.size(), 25u);
  const double start = r.initial->geodesic, end = r.epochs.back().eval.geodesic;
  EXPECT_LT(end, start / 4) << "eval geodesic " << start << " -> " << end;
  EXPECT_LT(r.epochs.back().train.at("geodesic"), r.epochs.front().train.at("geodesic") / 3);
  EXPECT_GT(r.epochs.back().eval.chart_accuracy, 0.9);
  for (const auto& e : r.epochs) EXPECT_TRUE(std::isfinite(e.train.at("total")));
}

TEST(Train, DiffusionModeLowersItsLoss) {
  const data::LatentDataset ds = teacher_data(64, 6, 0.05);
  const ModelConfig c = small_config();
  train::TrainOptions o;
  o.mode = train::TrainMode::Diffusion;
  o.epochs = 10, o.batch = 16, o.seed = 4, o.adam.lr = 0.01;
  const train::TrainResult r = train::train_world_model(c, init_params(c, 4), ds, o, nullptr);
  EXPECT_LT(r.epochs.back().train.at("total"), 0.5 * r.epochs.front().train.at("total"));
  EXPECT_GT(r.epochs.back().train.at("chart_accuracy"), r.epochs.front().train.at("chart_accuracy"));
}

TEST(Train, BindsAndFreezesTheDataCenters) {
  const data::LatentDataset ds = teacher_data(16, 4, 0.1);
  const ModelConfig c = small_config();
  train::TrainOptions o;
  o.epochs = 2, o.batch = 8;
  const WorldModelParams<double> init = init_params(c, 5);
  const train::TrainResult r = train::train_world_model(c, init, ds, o, nullptr);
  const Mat<double> bound = geom::project_to_ball(ds.chart_centers);
  EXPECT_EQ(r.params.potential_net.chart_tok.chart_centers, bound);
  EXPECT_EQ(r.params.control_net.chart_tok.chart_centers, bound);
  EXPECT_EQ(r.params.chart_predictor.chart_tok.chart_centers, bound);
  // Everything else trains; spectral buffers are written back (training mode).
  EXPECT_NE(r.params.momentum_init.weight, init.momentum_init.weight);
  EXPECT_NE(r.params.potential_net.z_embed.u, init.potential_net.z_embed.u);
}

class Resume : public ::testing::TestWithParam<train::TrainMode> {};

TEST_P(Resume, ContinuesBitForBit) {
  const Dir d(std::string("train_resume_") + train::train_mode_name(GetParam()));
  const data::LatentDataset ds = teacher_data(40, 5, 0.05);
  const ModelConfig c = small_config();
  train::TrainOptions o;
  o.mode = GetParam();
  o.epochs = 4, o.batch = 16, o.seed = 9, o.adam.lr = 0.005, o.eval_sequences = 8;
  // Uninterrupted.
  o.checkpoint_path = d / "full.ckpt", o.log_path = d / "full.csv";
  const train::TrainResult full = train::train_world_model(c, init_params(c, 9), ds, o, nullptr);
  // Interrupted after 2 epochs, then resumed (the resumed run appends to the same log).
  train::TrainOptions first = o;
  first.epochs = 2, first.checkpoint_path = d / "part.ckpt", first.log_path = d / "part.csv";
  train::train_world_model(c, init_params(c, 9), ds, first, nullptr);
  train::TrainOptions rest = o;
  rest.checkpoint_path = d / "part.ckpt", rest.log_path = d / "part.csv";
  const train::TrainResult resumed = train::resume_training(d / "part.ckpt", c, ds, rest, nullptr);
  ASSERT_EQ(resumed.epochs.size(), 2u);
  EXPECT_FALSE(resumed.initial);
  EXPECT_TRUE(weights_bytes(full.params, c) == weights_bytes(resumed.params, c));
  // Checkpoints (weights, Adam state, counters) agree too.
  const io::File a = io::read(d / "full.ckpt"), b = io::read(d / "part.ckpt");
  EXPECT_EQ(a.metadata, b.metadata);
  ASSERT_EQ(a.tensors.size(), b.tensors.size());
  for (const auto& [name, t] : a.tensors) EXPECT_TRUE(t.bytes == b.tensors.at(name).bytes) << name;
  // The logs match row for row (apart from wall-clock seconds): epochs 0..4.
  const auto la = lines(d / "full.csv"), lb = lines(d / "part.csv");
  ASSERT_EQ(la.size(), 6u);
  ASSERT_EQ(lb.size(), la.size());
  EXPECT_EQ(la[0], lb[0]);
  for (size_t i = 1; i < la.size(); ++i) EXPECT_EQ(without_seconds(la[i]), without_seconds(lb[i]));
  for (size_t e = 0; e < 2; ++e)
    for (const auto& [t, v] : full.epochs[e + 2].train) EXPECT_EQ(v, resumed.epochs[e].train.at(t)) << t;
}

INSTANTIATE_TEST_SUITE_P(Modes, Resume, ::testing::Values(train::TrainMode::Rollout, train::TrainMode::Diffusion),
                         [](const auto& info) { return std::string(train::train_mode_name(info.param)); });

TEST(Train, ResumeDropsLogRowsPastTheCheckpoint) {
  // An interrupted run may have logged an epoch after its last checkpoint; resuming rewrites it.
  const Dir d("train_resume_log");
  const data::LatentDataset ds = teacher_data(16, 4, 0.0);
  const ModelConfig c = small_config();
  train::TrainOptions o;
  o.epochs = 2, o.batch = 8, o.checkpoint_path = d / "run.ckpt", o.log_path = d / "run.csv";
  train::train_world_model(c, init_params(c, 1), ds, o, nullptr);
  std::ofstream(d / "run.csv", std::ios::app) << "3,0,0,0,0,0\n";
  train::TrainOptions more = o;
  more.epochs = 3;
  train::resume_training(d / "run.ckpt", c, ds, more, nullptr);
  const auto l = lines(d / "run.csv");
  ASSERT_EQ(l.size(), 5u);
  EXPECT_EQ(l[4].substr(0, 2), "3,");
  EXPECT_GT(l[4].size(), 20u);
}

TEST(Train, ResumeRefusesADifferentRun) {
  const Dir d("train_resume_refuse");
  const data::LatentDataset ds = teacher_data(16, 4, 0.0);
  const ModelConfig c = small_config();
  train::TrainOptions o;
  o.epochs = 1, o.batch = 8, o.checkpoint_path = d / "run.ckpt";
  train::train_world_model(c, init_params(c, 1), ds, o, nullptr);
  auto refused = [&](train::TrainOptions x, const data::LatentDataset& data, const ModelConfig& cc, const std::string& needle) {
    x.epochs = 2;
    try {
      train::resume_training(d / "run.ckpt", cc, data, x, nullptr);
      ADD_FAILURE() << "accepted; expected " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  train::TrainOptions x = o;
  x.batch = 4;
  refused(x, ds, c, "batch");
  x = o;
  x.seed = 2;
  refused(x, ds, c, "seed");
  x = o;
  x.adam.lr = 0.5;
  refused(x, ds, c, "optimiser options");
  x = o;
  x.mode = train::TrainMode::Diffusion;
  refused(x, ds, c, "mode");
  refused(o, teacher_data(16, 4, 0.2), c, "data_fingerprint");
  ModelConfig other = c;
  other.dt = 0.02;
  refused(o, ds, other, "model configuration");
  x = o;
  x.epochs = 0;
  EXPECT_THROW(train::resume_training(d / "run.ckpt", c, ds, x, nullptr), InputError);
}

TEST(Train, CheckpointHoldsTheRunState) {
  const Dir d("train_ckpt_state");
  const data::LatentDataset ds = teacher_data(8, 3, 0.0);
  const ModelConfig c = small_config();
  train::TrainOptions o;
  o.epochs = 1, o.batch = 8, o.checkpoint_path = d / "run.ckpt";
  const train::TrainResult r = train::train_world_model(c, init_params(c, 1), ds, o, nullptr);
  const train::Checkpoint k = train::load_checkpoint(d / "run.ckpt");
  EXPECT_TRUE(k.config.use_jump);  // saved with the configuration given, jumps on
  EXPECT_TRUE(weights_bytes(k.params, c) == weights_bytes(r.params, c));
  EXPECT_EQ(k.state.epochs_done, 1);
  EXPECT_GT(k.state.noise_calls, 0u);
  EXPECT_EQ(k.state.run.at("data_fingerprint"), train::dataset_fingerprint(ds));
  EXPECT_TRUE(k.file.has("adam.exp_avg.momentum_init.net.weight"));
}

}  // namespace
}  // namespace cwm::test
