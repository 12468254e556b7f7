// The whole Phase-2 loss gradient under the trainable rotation variants (cayley, exp, and the
// reference's boris-reference) and with the curl-size penalty on, against central finite
// differences (extrapolated, grad_check.hpp) in weight space, on small golden models in the
// Phase-2 setup (jumps off, buffers converged: see model_check.hpp). The screened-Poisson points
// are constants of the loss, so the differences hold them at the unperturbed rollout's points,
// as in model_backward_test.cpp.
//
// Also: the penalty is reference-exact when off (no term, the same total and gradient bit for
// bit as a config that never heard of it), the templated forward agrees with the taped one, and
// the loss config writes w_curl_size only when it is on.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "integrators/substeps/variant_names.hpp"
#include "losses/loss_io.hpp"
#include "model_check.hpp"
#include "support/golden.hpp"

namespace cwm::test {
namespace {

struct Case {
  std::string golden;
  RotationVariant rotation;
  double curl_share;  // > 0: the penalty on, weighted so that it adds curl_share to the total
};

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  std::string n = info.param.golden + "_" + to_string(info.param.rotation) + (info.param.curl_share > 0 ? "_penalty" : "");
  for (char& ch : n)
    if (ch == '-' || ch == '/') ch = '_';
  return n;
}

ModelConfig phase2_setup(ModelConfig c) {
  c.use_jump = false;
  return c;
}

class Phase2Rotation : public ::testing::TestWithParam<Case> {
 protected:
  Golden g{GetParam().golden};
  ModelConfig c = phase2_setup(g.config);
  WorldModelParams<double> w = with_converged_buffers(params_from_state_dict(g.weights, g.config, g.name), c);
  WorldModel<double> m{c, w};
  LossInputs in = read_loss_inputs(g.io, c, g.name);
  Index D = c.latent_dim;
  std::mt19937_64 rng{99};

  TensorNoise<double> noise() const { return TensorNoise<double>(*in.phase2_noise, in.phase2.B(), D); }
};

TEST_P(Phase2Rotation, GradientAgreesWithFiniteDifferences) {
  const Case& k = GetParam();
  LossConfig cfg = *in.loss_config;
  if (k.curl_share > 0) {
    // The golden models' curls are small (|T| ~ 1e-4): weight the penalty so that it matters.
    LossConfig probe = cfg;
    probe.w_curl_size = 1;
    TensorNoise<double> np = noise();
    cfg.w_curl_size = k.curl_share / phase2_loss_and_grad(m, in.phase2, probe, np, nullptr, k.rotation).at("curl_size");
  }
  TensorNoise<double> n0 = noise();
  Gradients G;
  const LossResult L = phase2_loss_and_grad(m, in.phase2, cfg, n0, &G, k.rotation);
  ASSERT_EQ(L.terms.count("curl_size"), k.curl_share > 0 ? 1u : 0u);

  // The templated forward gives the same terms.
  TensorNoise<double> n1 = noise();
  const LossResult Lt = phase2_loss(m, in.phase2, cfg, n1, k.rotation);
  for (const auto& [name, v] : L.terms) EXPECT_NEAR(Lt.at(name), v, 1e-12 * std::max(1.0, std::abs(v))) << name;

  TensorNoise<double> n2 = noise();
  const RolloutOutput<double> base =
      rollout(m, in.phase2.z0, in.phase2.actions, in.phase2.rw0, n2, seed_scheme(), phase2_step_params(m, k.rotation));
  const PoissonSample<double> sample = poisson_sample(base, in.phase2, D, n2);
  LossConfig no_pde = cfg;
  no_pde.w_screened_poisson = 0;
  auto f = [&](const WorldModelParams<double>& ws) {
    const WorldModel<double> mm(c, ws);
    TensorNoise<double> nz = noise();
    const double rest = phase2_loss(mm, in.phase2, no_pde, nz, k.rotation).total();
    return rest + cfg.w_screened_poisson *
                      screened_poisson(mm, sample, poisson_router_weights(base.router_weights_final, sample, base.H, c.version),
                                       cfg.wm_screening_kappa);
  };
  EXPECT_NEAR(f(m.params()), L.total(), 1e-12 * std::max(1.0, std::abs(L.total())));
  double worst = 0;
  for (int dir = 0; dir < 3; ++dir) {
    const WeightDirectional wd = weight_directional(f, m.params(), c, G, rng);
    const double rev = wd.reverse, fd = wd.fd;
    worst = std::max(worst, relative_difference(rev, fd));
    EXPECT_LT(relative_difference(rev, fd), 1e-6) << "direction " << dir << ": reverse " << rev << ", fd " << fd;
  }
  std::cout << "  total " << L.total();
  if (k.curl_share > 0) std::cout << " (w_curl_size " << cfg.w_curl_size << " x curl_size " << L.at("curl_size") << ")";
  std::cout << ": largest relative error " << worst << "\n";
}

INSTANTIATE_TEST_SUITE_P(Cases, Phase2Rotation,
                         ::testing::Values(Case{"tiny", RotationVariant::Cayley, 0}, Case{"tiny", RotationVariant::Exp, 0},
                                           Case{"default", RotationVariant::Cayley, 0}, Case{"default", RotationVariant::Exp, 0},
                                           Case{"tiny", RotationVariant::BorisReference, 1.0},
                                           Case{"default", RotationVariant::BorisReference, 1.0},
                                           Case{"default", RotationVariant::Cayley, 1.0},
                                           Case{"default", RotationVariant::Exp, 1.0}),
                         case_name);

// With the penalty off the loss is the reference's bit for bit: the default config and one that
// states w_curl_size = 0 give identical totals, terms and gradients (and the golden tests pin
// those to the reference); the term is absent; the written config has no w_curl_size key.
TEST(CurlSizePenalty, OffIsTheReference) {
  Golden g("default");
  const ModelConfig c = phase2_setup(g.config);
  const WorldModel<double> m(c, params_from_state_dict(g.weights, g.config, g.name));
  const LossInputs in = read_loss_inputs(g.io, c, g.name);
  const LossConfig ref = *in.loss_config;
  const LossConfig off = parse_loss_config_text(to_json(ref).dump().insert(1, "\"w_curl_size\": 0, "), "test");
  EXPECT_EQ(to_json(off), to_json(ref));
  EXPECT_FALSE(to_json(ref).contains("w_curl_size"));
  TensorNoise<double> n1(*in.phase2_noise, in.phase2.B(), c.latent_dim), n2(*in.phase2_noise, in.phase2.B(), c.latent_dim);
  Gradients g1, g2;
  const LossResult a = phase2_loss_and_grad(m, in.phase2, ref, n1, &g1);
  const LossResult b = phase2_loss_and_grad(m, in.phase2, off, n2, &g2, RotationVariant::BorisReference);
  EXPECT_EQ(a.terms, b.terms);
  EXPECT_EQ(a.terms.count("curl_size"), 0u);
  g1.add(g2, -1.0);
  EXPECT_EQ(g1.squared_norm(), 0.0);

  LossConfig on = ref;
  on.w_curl_size = 0.25;
  const nlohmann::json j = to_json(on);
  ASSERT_TRUE(j.contains("w_curl_size"));
  EXPECT_EQ(j["w_curl_size"].get<double>(), 0.25);
  EXPECT_EQ(parse_loss_config(j).w_curl_size, 0.25);
  EXPECT_THROW(parse_loss_config_text(R"({"w_curl_size": -1})", "test"), InputError);
}

}  // namespace
}  // namespace cwm::test
