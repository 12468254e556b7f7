// Training data files (data/latent_dataset.hpp): round trip, the batch alignment of each mode, and
// one clean rejection per class of bad data.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "data/latent_dataset.hpp"
#include "data/teacher.hpp"
#include "integrators/fields/analytic.hpp"

namespace cwm::test {
namespace {

ModelConfig small_config() {
  ModelConfig c;
  c.latent_dim = 4, c.action_dim = 2, c.num_charts = 3, c.d_model = 8;
  return c;
}

data::LatentDataset small_data() {
  const ModelConfig c = small_config();
  fields::HarmonicField<double> f(c.latent_dim, 1.0);
  data::TeacherOptions o;
  o.sequences = 6, o.length = 5, o.seed = 3, o.jump_probability = 0.2;
  return data::generate_teacher_data(f, c, data::step_params_of(c), o);
}

// Expects parsing `f` to fail with a message containing `needle`, on one line.
void expect_rejected(const io::File& f, const std::string& needle) {
  try {
    data::dataset_from_file(io::parse(io::serialize(f), "bad.safetensors"), "bad.safetensors");
    ADD_FAILURE() << "accepted; expected an error mentioning " << needle;
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(needle), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

void set_double(io::File& f, const std::string& name, size_t i, double x) {
  io::Tensor& t = f.tensors.at(name);
  std::vector<double> v = t.to_doubles();
  v[i] = x;
  t = io::Tensor::from_doubles(t.dtype, t.shape, v);
}

TEST(LatentDataset, RoundTripsThroughAFile) {
  const data::LatentDataset ds = small_data();
  const data::LatentDataset back = data::dataset_from_file(io::parse(io::serialize(data::dataset_to_file(ds)), "x"), "x");
  EXPECT_EQ(back.S, 6);
  EXPECT_EQ(back.T, 5);
  EXPECT_EQ(back.z_all, ds.z_all);
  EXPECT_EQ(back.rw_all, ds.rw_all);
  EXPECT_EQ(back.actions, ds.actions);
  EXPECT_EQ(back.chart_centers, ds.chart_centers);
  EXPECT_EQ(back.K_all, ds.K_all);
  EXPECT_EQ(back.metadata.at("generator"), "cwm make-data");
  EXPECT_NO_THROW(data::check_dataset_matches(back, small_config(), "x"));
  ModelConfig other = small_config();
  other.num_charts = 4;
  EXPECT_THROW(data::check_dataset_matches(back, other, "x"), InputError);
}

TEST(LatentDataset, RolloutBatchesScoreStepTAgainstFrameTPlusOne) {
  const data::LatentDataset ds = small_data();
  const Phase2Batch b = data::rollout_batch(ds, {4, 1});
  const Index D = ds.D, A = ds.A, K = ds.K, H = ds.T - 1;
  ASSERT_EQ(b.B(), 2);
  EXPECT_EQ(b.z0.row(0), ds.z_all.block(4, 0, 1, D));
  EXPECT_EQ(b.rw0.row(1), ds.rw_all.block(1, 0, 1, K));
  EXPECT_EQ(b.actions.cols(), H * A);
  EXPECT_EQ(b.actions.row(0), ds.actions.block(4, 0, 1, H * A));
  for (Index t = 0; t < H; ++t) {
    EXPECT_EQ(b.z_targets.block(1, t * D, 1, D), ds.z_all.block(1, (t + 1) * D, 1, D));
    EXPECT_EQ(b.chart_targets[size_t(H + t)], ds.label(1, t + 1));
  }
  EXPECT_NO_THROW(validate_phase2_batch(b, small_config()));
  const DiffusionBatch d = data::diffusion_batch(ds, {2, 0, 5});
  EXPECT_EQ(d.z_all.row(1), ds.z_all.row(0));
  EXPECT_EQ(d.K_all[size_t(2 * ds.T + 3)], ds.label(5, 3));
  EXPECT_NO_THROW(validate_diffusion_batch(d, small_config()));
}

TEST(LatentDataset, RejectsEachClassOfBadData) {
  const io::File good = data::dataset_to_file(small_data());
  io::File f = good;
  f.tensors.erase("rw_all");
  expect_rejected(f, "missing tensor 'rw_all'");

  f = good;  // shape mismatch between tensors
  f.tensors["actions"] = io::Tensor::from_doubles(io::DType::F64, {6, 4, 2}, std::vector<double>(48, 0.0));
  expect_rejected(f, "'actions' has shape [6, 4, 2]");
  f = good;
  f.tensors["rw_all"] = io::Tensor::from_doubles(io::DType::F64, {6, 5, 2}, std::vector<double>(60, 0.5));
  expect_rejected(f, "'rw_all' has shape [6, 5, 2], expected [6, 5, 3]");
  f = good;
  f.tensors["z_all"] = io::Tensor::from_doubles(io::DType::F64, {6, 20}, std::vector<double>(120, 0.0));
  expect_rejected(f, "'z_all' has shape [6, 20], expected rank 3");

  f = good;  // chart index out of range
  std::vector<int64_t> k = f.at("K_all").to_int64();
  k[7] = 3;
  f.tensors["K_all"] = io::Tensor::from_int64(io::DType::I64, {6, 5}, k);
  expect_rejected(f, "K_all[1, 2] = 3 is outside [0, 3)");
  k[7] = -1;
  f.tensors["K_all"] = io::Tensor::from_int64(io::DType::I64, {6, 5}, k);
  expect_rejected(f, "is outside [0, 3)");
  f = good;
  f.tensors["K_all"] = io::Tensor::from_doubles(io::DType::F64, {6, 5}, std::vector<double>(30, 0.0));
  expect_rejected(f, "'K_all' has dtype F64, expected I64");

  f = good;  // points outside the ball
  set_double(f, "z_all", 4 * 5 * 4 + 2 * 4 + 1, 1.5);
  expect_rejected(f, "z_all[4, 2] lies outside the unit ball");
  f = good;
  set_double(f, "chart_centers", 2 * 4, -1.0);
  expect_rejected(f, "chart_centers[2] lies outside the unit ball");

  f = good;  // NaN and infinity
  set_double(f, "z_all", 3, std::numeric_limits<double>::quiet_NaN());
  expect_rejected(f, "'z_all' has a non-finite entry at [0, 0] component 3");
  f = good;
  set_double(f, "actions", 13, std::numeric_limits<double>::infinity());
  expect_rejected(f, "'actions' has a non-finite entry at [1, 1] component 1");

  f = good;  // router weights that are not probabilities
  set_double(f, "rw_all", 0, 0.9);
  set_double(f, "rw_all", 1, 0.9);
  expect_rejected(f, "rw_all[0, 0] is not a probability vector");
}

}  // namespace
}  // namespace cwm::test
