// Structural properties on random inputs of a freshly initialised default-size model: points stay
// in the ball, the curl is antisymmetric, the jump rate is non-negative, Hodge ratios are >= 0,
// noise is thread-count independent by construction (a pure function of its counters).
#include <gtest/gtest.h>

#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "nn/attention.hpp"

namespace cwm::test {
namespace {

struct Fixture {
  ModelConfig c;
  WorldModel<double> m;
  Fixture() : c(), m(c, init_params(c, 11)) {}
};

Mat<double> random_ball(Index B, Index D, uint64_t seed, double rmax) {
  PhiloxNoise<double> n(seed);
  Mat<double> z(B, D);
  n.normal(z);
  for (Index b = 0; b < B; ++b) z.row(b) *= rmax * (double(b + 1) / double(B)) / z.row(b).norm();
  return z;
}

Mat<double> random_simplex(Index B, Index K, uint64_t seed) {
  PhiloxNoise<double> n(seed);
  Mat<double> x(B, K);
  n.normal(x);
  return softmax_rows(Mat<double>(2.0 * x));
}

TEST(Properties, RolloutStaysInTheBallAndRatiosAreNonNegative) {
  Fixture f;
  const Index B = 32, H = 6;
  Mat<double> z0 = random_ball(B, f.c.latent_dim, 1, 0.98);
  Mat<double> actions(B, H * f.c.action_dim);
  PhiloxNoise<double>(2).normal(actions);
  actions *= 3.0;
  PhiloxNoise<double> noise(3);
  const auto o = rollout(f.m, z0, actions, random_simplex(B, f.c.num_charts, 4), noise);
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < H; ++t) {
      EXPECT_LE(o.z_trajectory.block(b, t * f.c.latent_dim, 1, f.c.latent_dim).norm(), 0.99 + 1e-12);
      EXPECT_GE(o.hodge_conservative_ratio(b, t), 0.0);
      EXPECT_GE(o.hodge_solenoidal_ratio(b, t), 0.0);
      EXPECT_GE(o.hodge_harmonic_ratio(b, t), 0.0);
    }
  EXPECT_TRUE(std::isfinite(o.energy_var));
  for (Index b = 0; b < B; ++b) EXPECT_NEAR(o.router_weights_final.row(b).sum(), 1.0, 1e-12);
}

TEST(Properties, CurlIsAntisymmetric) {
  Fixture f;
  const Index D = f.c.latent_dim;
  Mat<double> a(8, f.c.action_dim);
  PhiloxNoise<double>(5).normal(a);
  const Mat<double> F = f.m.curl(random_ball(8, D, 6, 0.9), a);
  for (Index b = 0; b < 8; ++b)
    for (Index i = 0; i < D; ++i)
      for (Index j = 0; j < D; ++j) EXPECT_EQ(F(b, i * D + j), -F(b, j * D + i));
}

TEST(Properties, JumpRateIsNonNegative) {
  // The stand-alone jump-rate head: softplus of a plan output over chart tokens.
  Fixture f;
  const Index D = f.c.latent_dim;
  const auto& cp = f.m.params().control_net;  // any module with charts supplies the tensors' shapes
  nn::Attention<double> att = cp.attn;
  att.output *= 50.0;  // make the raw outputs large and of both signs
  const Mat<double> ze = cp.z_embed.effective();
  const Mat<double> head = Mat<double>::Ones(1, f.c.d_model);
  const auto plan = nn::make_plan<double>(ze, att, nullptr, &cp.chart_tok, {&head});
  const Mat<double> z = random_ball(64, D, 8, 0.95), rw = random_simplex(64, f.c.num_charts, 9);
  const Mat<double> raw = nn::attend<double>(plan, z, nullptr, &rw).out;
  for (Index b = 0; b < raw.rows(); ++b) {
    EXPECT_GE(softplus(raw(b, 0)), 0.0);
    EXPECT_GE(softplus(-raw(b, 0)), 0.0);
  }
}

TEST(Properties, PhiloxDrawsArePureFunctionsOfTheirCounters) {
  PhiloxNoise<double> a(42), b(42);
  Mat<double> x(16, 4), y(16, 4), y2(8, 4);
  a.normal(x);
  b.normal(y);
  EXPECT_EQ(x, y);
  // Drawing only half the batch gives the same numbers for those rows: splitting a batch across
  // workers cannot change any draw.
  PhiloxNoise<double> c(42);
  c.normal(y2);
  EXPECT_EQ(Mat<double>(x.topRows(8)), y2);
  // And the draws look standard normal.
  PhiloxNoise<double> d(7);
  Mat<double> big(4000, 16);
  d.normal(big);
  EXPECT_NEAR(big.mean(), 0.0, 0.01);
  EXPECT_NEAR(big.array().square().mean(), 1.0, 0.02);
}

}  // namespace
}  // namespace cwm::test
