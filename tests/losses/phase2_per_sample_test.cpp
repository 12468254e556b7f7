// The per-sample gradient reduction (losses/phase2_per_sample.hpp):
//   - shard invariance: on R = 1, 2, 3 ranks (threads with an in-process exchange) the loss, the
//     gradient and the weights after two Adam steps are the same bits on every rank and for
//     every R, with more Poisson points than the sub-sample (the permutation draw) and a batch
//     that no R > 1 divides evenly;
//   - correctness: it equals the batched reduction (phase2_loss_and_grad on the same Philox
//     stream) to rounding, advances the stream as far, and agrees with central differences
//     (extrapolated) in weight space on a small model.
#include <gtest/gtest.h>

#include "data/latent_dataset.hpp"
#include "losses/phase2_per_sample.hpp"
#include "model_check.hpp"
#include "support/in_process_shards.hpp"
#include "support/training_fixture.hpp"
#include "train/adam.hpp"

namespace cwm::test {
namespace {

ModelConfig phase2_small() {
  ModelConfig c = small_config();
  c.use_jump = false;  // the Phase-2 setup
  return c;
}

std::vector<double> flat(Gradients g) {
  std::vector<double> v;
  g.visit([&](const std::string&, Mat<double>& t, const std::vector<int64_t>&) { v.insert(v.end(), t.data(), t.data() + t.size()); });
  return v;
}

Phase2Batch batch_of(const data::LatentDataset& ds, Index first, Index n) {
  std::vector<Index> rows;
  for (Index i = 0; i < n; ++i) rows.push_back(first + i);
  return data::rollout_batch(ds, rows);
}

// The reference's weights plus, when share > 0, the curl-size penalty weighted so that it adds
// `share` to the total at (m, batch): the small model's curls are tiny (curl_size ~ 1e-13).
LossConfig with_curl_share(const WorldModel<double>& m, const Phase2Batch& batch, double share) {
  LossConfig cfg;
  if (share == 0) return cfg;
  LossConfig probe;
  probe.w_curl_size = 1;
  PhiloxNoise<double> n(0);
  cfg.w_curl_size = share / phase2_loss_and_grad(m, batch, probe, n, nullptr).at("curl_size");
  return cfg;
}

// What one rank ends with after two training steps.
struct RankRun {
  std::vector<LossResult> losses;
  std::vector<std::vector<double>> grads;
  std::vector<std::byte> weights;
  std::uint64_t calls = 0;
};

RankRun two_steps(const ModelConfig& c, const data::LatentDataset& ds, const LossConfig& cfg, const Shard& shard) {
  WorldModel<double> m(c, init_params(c, 11));
  train::AdamOptions ao;
  ao.lr = 0.01;
  train::Adam adam(c, m.params(), ao);
  PhiloxStream noise{7, 0};
  RankRun r;
  for (int step = 0; step < 2; ++step) {
    Gradients g;
    r.losses.push_back(phase2_loss_and_grad_per_sample(m, batch_of(ds, 7 * step, 7), cfg, noise, &g, SpectralMode::Train,
                                                       RotationVariant::BorisReference, shard));
    r.grads.push_back(flat(g));
    adam.step(m.mutable_params(), g);
    m.prepare();
  }
  r.weights = weights_bytes(m.params(), c);
  r.calls = noise.call;
  return r;
}

TEST(PerSampleReduction, IsBitIdenticalOnEveryShardCount) {
  const ModelConfig c = phase2_small();
  const data::LatentDataset ds = teacher_data(14, 11, 0.0);  // B = 7, H = 10: 70 Poisson candidates > 64
  for (const double curl : {0.0, 0.5}) {
    const LossConfig cfg = with_curl_share(WorldModel<double>(c, init_params(c, 11)), batch_of(ds, 0, 7), curl);
    const RankRun one = two_steps(c, ds, cfg, Shard{});
    for (int R = 1; R <= 3; ++R) {
      std::vector<RankRun> runs(static_cast<size_t>(R));
      run_on_shards(R, [&](const Shard& s) { runs[size_t(s.rank)] = two_steps(c, ds, cfg, s); });
      for (int r = 0; r < R; ++r) {
        const RankRun& x = runs[size_t(r)];
        SCOPED_TRACE("R = " + std::to_string(R) + ", rank " + std::to_string(r) + ", curl share " + std::to_string(curl));
        for (size_t s = 0; s < 2; ++s) {
          EXPECT_EQ(x.losses[s].terms, one.losses[s].terms);
          EXPECT_TRUE(x.grads[s] == one.grads[s]) << "step " << s;
        }
        EXPECT_TRUE(x.weights == one.weights);
        EXPECT_EQ(x.calls, one.calls);
      }
    }
  }
}

TEST(PerSampleReduction, EqualsTheBatchedReductionToRounding) {
  const ModelConfig c = phase2_small();
  const WorldModel<double> m(c, init_params(c, 12));
  for (const Index T : {5, 11}) {  // B*H = 24 and 70 (> 64: the sub-sampling permutation)
    const data::LatentDataset ds = teacher_data(7, T, 0.0);
    const Phase2Batch batch = batch_of(ds, 0, 7);
    for (const double curl : {0.0, 0.5}) {
      const LossConfig cfg = with_curl_share(m, batch, curl);
      PhiloxNoise<double> batched_noise(5, 3);
      Gradients gb, gp;
      const LossResult lb = phase2_loss_and_grad(m, batch, cfg, batched_noise, &gb);
      PhiloxStream stream{5, 3};
      const LossResult lp = phase2_loss_and_grad_per_sample(m, batch, cfg, stream, &gp, RotationVariant::BorisReference);
      EXPECT_EQ(stream.call, batched_noise.calls());
      ASSERT_EQ(lb.terms.size(), lp.terms.size());
      double worst_term = 0;
      for (const auto& [name, v] : lb.terms) {
        EXPECT_NEAR(lp.at(name), v, 1e-12 * std::max(1.0, std::abs(v))) << name;
        worst_term = std::max(worst_term, std::abs(lp.at(name) - v) / std::max(1e-300, std::abs(v)));
      }
      const std::vector<double> vb = flat(gb), vp = flat(gp);
      double diff = 0, norm = 0;
      for (size_t i = 0; i < vb.size(); ++i) diff = std::max(diff, std::abs(vb[i] - vp[i])), norm = std::max(norm, std::abs(vb[i]));
      EXPECT_LT(diff, 1e-12 * norm) << "T " << T << ", curl share " << curl;
      std::cout << "  T " << T << " curl share " << curl << ": terms within " << worst_term << " (relative), gradient max |diff| "
                << diff << " of max |g| " << norm << "\n";
    }
  }
}

TEST(PerSampleReduction, AgreesWithFiniteDifferences) {
  const ModelConfig c = phase2_small();
  const WorldModel<double> m(c, with_converged_buffers(init_params(c, 13), c));
  const data::LatentDataset ds = teacher_data(5, 6, 0.0);
  const Phase2Batch batch = batch_of(ds, 0, 5);
  for (const double share : {0.0, 0.5}) {
    const LossConfig cfg = with_curl_share(m, batch, share);
    Gradients G;
    PhiloxStream stream{9, 0};
    const LossResult L = phase2_loss_and_grad_per_sample(m, batch, cfg, stream, &G, RotationVariant::BorisReference);
    // The Poisson points are constants of the loss (and with jumps off its chart weights are
    // rw0): the differences hold them at the unperturbed rollout's.
    PhiloxNoise<double> n0(9, 0);
    const RolloutOutput<double> base = rollout(m, batch.z0, batch.actions, batch.rw0, n0, seed_scheme(), phase2_step_params(m, RotationVariant::BorisReference));
    const PoissonSample<double> sample = poisson_sample(base, batch, c.latent_dim, n0);
    LossConfig no_pde = cfg;
    no_pde.w_screened_poisson = 0;
    auto f = [&](const WorldModelParams<double>& ws) {
      const WorldModel<double> mm(c, ws);
      PhiloxNoise<double> nz(9, 0);
      return phase2_loss(mm, batch, no_pde, nz).total() +
             cfg.w_screened_poisson * screened_poisson(mm, sample, poisson_router_weights(base.router_weights_final, sample, base.H, c.version),
                                                       cfg.wm_screening_kappa);
    };
    EXPECT_NEAR(f(m.params()), L.total(), 1e-12 * std::max(1.0, std::abs(L.total())));
    std::mt19937_64 rng(21);
    for (int dir = 0; dir < 3; ++dir) {
      const WeightDirectional wd = weight_directional(f, m.params(), c, G, rng);
      const double rev = wd.reverse, fd = wd.fd;
      EXPECT_LT(relative_difference(rev, fd), 1e-6) << "direction " << dir << ": reverse " << rev << ", fd " << fd;
      std::cout << "  curl share " << share << ", direction " << dir << ": reverse " << rev << ", finite differences " << fd << ", relative difference "
                << relative_difference(rev, fd) << "\n";
    }
  }
}

TEST(PerSampleReduction, NamesAndBadShards) {
  EXPECT_EQ(parse_gradient_reduction("per-sample"), GradientReduction::PerSample);
  EXPECT_EQ(parse_gradient_reduction("batched"), GradientReduction::Batched);
  EXPECT_STREQ(gradient_reduction_name(GradientReduction::PerSample), "per-sample");
  EXPECT_THROW(parse_gradient_reduction("tree"), InputError);
  // More ranks than samples: the ranks without samples still take part.
  const ModelConfig c = phase2_small();
  const WorldModel<double> m(c, init_params(c, 14));
  const Phase2Batch batch = batch_of(teacher_data(2, 4, 0.0), 0, 2);
  std::vector<std::vector<double>> g(3);
  run_on_shards(3, [&](const Shard& s) {
    PhiloxStream n{1, 0};
    Gradients gs;
    phase2_loss_and_grad_per_sample(m, batch, LossConfig{}, n, &gs, RotationVariant::BorisReference, s);
    g[size_t(s.rank)] = flat(gs);
  });
  PhiloxStream n{1, 0};
  Gradients g1;
  phase2_loss_and_grad_per_sample(m, batch, LossConfig{}, n, &g1, RotationVariant::BorisReference);
  for (const auto& v : g) EXPECT_TRUE(v == flat(g1));
}

}  // namespace
}  // namespace cwm::test
