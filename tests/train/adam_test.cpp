// Adam with parameter groups and clipping (train/adam.hpp): the torch update rule, the chart
// centers' 0.1x rate and their freezing, clipping of the unfrozen norm, state round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "model/model_io.hpp"
#include "train/adam.hpp"

namespace cwm::test {
namespace {

using train::Adam;
using train::AdamOptions;
using train::ParamGroup;

ModelConfig tiny() {
  ModelConfig c;
  c.latent_dim = 3, c.action_dim = 2, c.num_charts = 3, c.d_model = 4;
  return c;
}

// Fills every trainable gradient with f(name, flat index).
template <class F>
void fill(Gradients& g, F f) {
  g.visit([&](const std::string& name, Mat<double>& m, const std::vector<int64_t>&) {
    for (Index i = 0; i < m.size(); ++i) m.data()[i] = f(name, i);
  });
}

// Every trainable tensor, copied, by name.
std::map<std::string, Mat<double>> trainables(WorldModelParams<double> w, const ModelConfig& c) {
  std::map<std::string, Mat<double>> out;
  visit_trainable<double>(w, c, [&](const std::string& n, Mat<double>& m, const std::vector<int64_t>&) { out[n] = m; });
  return out;
}

double varying_grad(const std::string& name, Index i) { return std::sin(double(i) + 0.1 * double(name.size())) * 0.3; }

TEST(Adam, GroupsChartCentersApart) {
  EXPECT_EQ(train::param_group_of("potential_net.chart_tok.chart_centers"), ParamGroup::ChartCenters);
  EXPECT_EQ(train::param_group_of("chart_predictor.chart_tok.chart_centers"), ParamGroup::ChartCenters);
  EXPECT_EQ(train::param_group_of("control_net.chart_tok.chart_embeddings"), ParamGroup::Base);
  EXPECT_EQ(train::param_group_of("momentum_init.net.weight"), ParamGroup::Base);
}

TEST(Adam, FirstStepMovesEveryWeightByTheGroupRate) {
  // With m = (1-b1) g and v = (1-b2) g^2 the bias-corrected step is lr g / (|g| + eps): -lr sign(g).
  const ModelConfig c = tiny();
  WorldModelParams<double> w = init_params(c, 1);
  const auto before = trainables(w, c);
  AdamOptions o;
  o.lr = 0.01;
  o.max_grad_norm = 0;
  Adam adam(c, w, o);
  Gradients g(c, w);
  fill(g, [](const std::string&, Index i) { return i % 2 ? 0.5 : -2.0; });
  adam.step(w, g);
  const auto after = trainables(w, c);
  for (const auto& [name, m0] : before) {
    const double lr = train::param_group_of(name) == ParamGroup::ChartCenters ? 0.001 : 0.01;
    for (Index i = 0; i < m0.size(); ++i) {
      const double gi = i % 2 ? 0.5 : -2.0;
      EXPECT_NEAR(after.at(name).data()[i] - m0.data()[i], -lr * gi / (std::abs(gi) + 1e-8), 1e-15) << name;
    }
  }
}

TEST(Adam, FollowsTheTorchRecursionOverSeveralSteps) {
  const ModelConfig c = tiny();
  WorldModelParams<double> w = init_params(c, 2);
  auto ref = trainables(w, c);
  std::map<std::string, Mat<double>> m, v;
  for (const auto& [n, x] : ref) m[n] = v[n] = Mat<double>::Zero(x.rows(), x.cols());
  AdamOptions o;
  o.lr = 3e-3, o.beta1 = 0.8, o.beta2 = 0.99, o.eps = 1e-6, o.max_grad_norm = 0;
  Adam adam(c, w, o);
  Gradients g(c, w);
  for (int t = 1; t <= 5; ++t) {
    fill(g, [&](const std::string& n, Index i) { return varying_grad(n, i) * double(t) - 0.05 * double(t * t); });
    std::map<std::string, Mat<double>> gm;
    g.visit([&](const std::string& n, Mat<double>& x, const std::vector<int64_t>&) { gm[n] = x; });
    adam.step(w, g);
    // m_hat / (sqrt(v_hat) + eps) with explicit bias corrections.
    for (auto& [n, x] : ref) {
      const double lr = train::param_group_of(n) == ParamGroup::ChartCenters ? 0.1 * o.lr : o.lr;
      m[n] = o.beta1 * m[n] + (1 - o.beta1) * gm[n];
      v[n] = o.beta2 * v[n] + (1 - o.beta2) * gm[n].cwiseProduct(gm[n]);
      const Mat<double> mh = m[n] / (1 - std::pow(o.beta1, t)), vh = v[n] / (1 - std::pow(o.beta2, t));
      x -= lr * mh.cwiseQuotient(Mat<double>((vh.cwiseSqrt().array() + o.eps).matrix()));
    }
  }
  EXPECT_EQ(adam.steps(), 5);
  const auto got = trainables(w, c);
  for (const auto& [n, x] : ref)
    for (Index i = 0; i < x.size(); ++i) EXPECT_NEAR(got.at(n).data()[i], x.data()[i], 1e-14 * std::max(1.0, std::abs(x.data()[i]))) << n;
}

TEST(Adam, FrozenChartCentersDoNotMoveNorCountInTheClippedNorm) {
  const ModelConfig c = tiny();
  WorldModelParams<double> w = init_params(c, 3);
  const auto before = trainables(w, c);
  AdamOptions o;
  o.max_grad_norm = 1.0;
  Adam adam(c, w, o);
  adam.freeze_chart_centers();
  Gradients g(c, w);
  // Centers get a huge gradient; the rest a small one whose norm is below the threshold.
  double rest_sq = 0;
  fill(g, [&](const std::string& n, Index i) {
    if (train::param_group_of(n) == ParamGroup::ChartCenters) return 1e6;
    const double x = 1e-3 * varying_grad(n, i);
    rest_sq += x * x;
    return x;
  });
  const train::StepReport r = adam.step(w, g);
  EXPECT_NEAR(r.grad_norm, std::sqrt(rest_sq), 1e-15);
  EXPECT_EQ(r.clip_scale, 1.0);
  const auto after = trainables(w, c);
  int centers = 0;
  for (const auto& [n, m0] : before) {
    if (train::param_group_of(n) != ParamGroup::ChartCenters) continue;
    ++centers;
    EXPECT_EQ(after.at(n), m0) << n;  // bit for bit
  }
  EXPECT_EQ(centers, 3);
}

TEST(Adam, ClipsTheGradientToMaxNorm) {
  const ModelConfig c = tiny();
  WorldModelParams<double> w = init_params(c, 4);
  AdamOptions o;
  o.max_grad_norm = 0.5;
  Adam adam(c, w, o);
  Gradients g(c, w);
  fill(g, [](const std::string& n, Index i) { return 10.0 * varying_grad(n, i); });
  const double n0 = std::sqrt(g.squared_norm());
  ASSERT_GT(n0, 1.0);
  const train::StepReport r = adam.step(w, g);
  EXPECT_NEAR(r.grad_norm, n0, 1e-12 * n0);
  EXPECT_NEAR(r.clip_scale, 0.5 / (n0 + 1e-6), 1e-15);
  EXPECT_NEAR(std::sqrt(g.squared_norm()), 0.5, 1e-6);  // the clipped gradient is left in g
}

TEST(Adam, NonFiniteGradientThrowsBeforeChangingAnything) {
  const ModelConfig c = tiny();
  WorldModelParams<double> w = init_params(c, 5);
  const auto before = trainables(w, c);
  Adam adam(c, w, AdamOptions{});
  Gradients g(c, w);
  fill(g, [](const std::string&, Index i) { return i == 3 ? std::numeric_limits<double>::quiet_NaN() : 1.0; });
  EXPECT_THROW(adam.step(w, g), std::runtime_error);
  EXPECT_EQ(adam.steps(), 0);
  EXPECT_EQ(trainables(w, c), before);
}

TEST(Adam, StateRoundTripsBitForBit) {
  const ModelConfig c = tiny();
  WorldModelParams<double> w = init_params(c, 6);
  AdamOptions o;
  o.lr = 0.02;
  Adam adam(c, w, o);
  adam.freeze_chart_centers();
  Gradients g(c, w);
  for (int t = 0; t < 3; ++t) {
    fill(g, [&](const std::string& n, Index i) { return varying_grad(n, i + t); });
    adam.step(w, g);
  }
  io::File f;
  adam.save(f);
  const io::File reread = io::parse(io::serialize(f), "adam state");
  Adam copy(c, w, o);
  copy.load(reread);
  EXPECT_EQ(copy.steps(), 3);
  EXPECT_TRUE(copy.chart_centers_frozen());
  WorldModelParams<double> w2 = w;
  fill(g, [](const std::string& n, Index i) { return varying_grad(n, 7 * i); });
  Gradients g2 = g;
  adam.step(w, g);
  copy.step(w2, g2);
  EXPECT_EQ(trainables(w, c), trainables(w2, c));

  AdamOptions other = o;
  other.lr = 0.03;
  Adam mismatched(c, w, other);
  EXPECT_THROW(mismatched.load(reread), InputError);
  io::File missing = f;
  missing.tensors.erase(missing.tensors.begin());
  EXPECT_THROW(Adam(c, w, o).load(missing), InputError);
}

TEST(Adam, RejectsBadOptions) {
  const ModelConfig c = tiny();
  const WorldModelParams<double> w = init_params(c, 7);
  AdamOptions o;
  o.lr = 0;
  EXPECT_THROW(Adam(c, w, o), InputError);
  o = {};
  o.beta2 = 1.0;
  EXPECT_THROW(Adam(c, w, o), InputError);
  o = {};
  o.max_grad_norm = -1;
  EXPECT_THROW(Adam(c, w, o), InputError);
}

}  // namespace
}  // namespace cwm::test
