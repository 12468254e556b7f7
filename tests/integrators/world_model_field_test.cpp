// The learned world model as a registered field (`world-model`, integrators/fields/
// world_model_spec.hpp), and the SUNDIALS and Boost.Odeint reference solutions on it agreeing to
// 1e-9 for both continuous models.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "integrators/fields/field_spec.hpp"
#include "model/world_model_field.hpp"
#include "grad/world_model_spec.hpp"
#include "integrators/reference/solvers.hpp"
#include "model/model_io.hpp"

namespace cwm {
namespace {

using ::testing::HasSubstr;

std::string weights(const std::string& name) { return std::string(CWM_GOLDEN_DIR) + "/" + name + ".weights.safetensors"; }

std::string error_of(const std::string& spec, int dim) {
  try {
    fields::make_field<double>(spec, dim);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(WorldModelFieldSpec, IsTheWorldModelFieldAtTheNamedContext) {
  fields::install_world_model_field<double>();
  const WorldModel<double> m = load_world_model(weights("tiny"));
  const int D = m.config().latent_dim, K = m.config().num_charts, A = m.config().action_dim;
  EXPECT_EQ(fields::world_model_latent_dim(weights("tiny")), D);
  const auto f = fields::make_field<double>("world-model:weights=" + weights("tiny") + ",chart=1,action=0.25", D);
  EXPECT_EQ(f->dim(), D);
  EXPECT_EQ(f->name(), "world-model:chart=1,action=0.25");
  EXPECT_EQ(f->has_curl(), m.config().use_boris);

  const Index B = 5;
  Mat<double> z(B, D);
  for (Index b = 0; b < B; ++b)
    for (int d = 0; d < D; ++d) z(b, d) = 0.1 * double(b + 1) * (d % 2 ? -0.7 : 0.5);
  Mat<double> rw = Mat<double>::Zero(B, K);
  rw.col(1).setOnes();
  WorldModelField<double> direct(m);
  direct.set_context(rw, Mat<double>::Constant(B, A, 0.25));
  FieldValues<double> a, b;
  f->evaluate(z, a);
  direct.evaluate(z, b);
  EXPECT_EQ(a.force, b.force);
  EXPECT_EQ(a.control, b.control);
  EXPECT_EQ(a.phi, b.phi);
  Mat<double> Fa, Fb;
  f->curl(z, Fa);
  direct.curl(z, Fb);
  EXPECT_EQ(Fa, Fb);

  // Uniform chart weights by default; sums with analytic fields work.
  const auto sum = fields::make_field<double>("world-model:weights=" + weights("tiny") + "+harmonic", D);
  EXPECT_THAT(sum->name(), HasSubstr("world-model:action=0+harmonic"));
}

TEST(WorldModelFieldSpec, ReportsMissingWeightsAndBadParameters) {
  fields::install_world_model_field<double>();
  EXPECT_THAT(error_of("world-model", 3), HasSubstr("needs weights: pass --weights FILE"));
  EXPECT_THAT(error_of("world-model:weights=" + weights("tiny"), 16), HasSubstr("latent_dim 3"));
  EXPECT_THAT(error_of("world-model:weights=" + weights("tiny") + ",chart=3", 3), HasSubstr("chart=3 is not in [0, 3)"));
  EXPECT_THAT(error_of("world-model:weights=" + weights("tiny") + ",temperature=1", 3), HasSubstr("unknown parameter"));
  // The fallback path of the installation is the CLI's --weights.
  fields::install_world_model_field<double>(weights("tiny"));
  EXPECT_EQ(fields::make_field<double>("world-model", 3)->dim(), 3);
  fields::install_world_model_field<double>();
  EXPECT_TRUE(fields::spec_uses_world_model("harmonic+world-model:chart=0"));
  EXPECT_FALSE(fields::spec_uses_world_model("harmonic+rank2-curl"));
}

// SUNDIALS and Odeint on the learned field: every pair agrees to 1e-9 at t_end.
class WorldModelReference : public ::testing::TestWithParam<std::tuple<std::string, reference::ModelKind>> {};

TEST_P(WorldModelReference, SundialsAndOdeintAgree) {
  const auto& [name, kind] = GetParam();
  fields::install_world_model_field<double>();
  const int D = fields::world_model_latent_dim(weights(name));
  const auto field = fields::make_field<double>("world-model:weights=" + weights(name) + ",chart=0,action=0.3", D);
  const reference::ContinuousModel model(*field, {kind, reference::MetricKind::poincare, 0.3, 1.0});
  const Index B = 3;
  Mat<double> z(B, D), p(B, D);
  for (Index b = 0; b < B; ++b)
    for (int d = 0; d < D; ++d) {
      z(b, d) = std::sin(1.0 + 0.7 * double(b) + 1.3 * d);
      p(b, d) = std::cos(0.4 + 1.1 * double(b) + 0.9 * d);
    }
  for (Index b = 0; b < B; ++b) z.row(b) *= (0.3 + 0.15 * double(b)) / z.row(b).norm();
  const double t_end = 0.5, tol = 1e-12;
  std::vector<std::pair<std::string, reference::Solution>> sundials, odeint;
  for (const char* s : {"cvode-adams", "cvode-bdf", "arkode-erk"})
    sundials.emplace_back(s, reference::solve(model, s, z, p, t_end, tol, tol));
  for (const char* s : {"odeint-rk78", "odeint-bs"}) odeint.emplace_back(s, reference::solve(model, s, z, p, t_end, tol, tol));
  double worst = 0;
  for (const auto& [sn, a] : sundials)
    for (const auto& [on, b] : odeint) {
      const double d = std::max((a.z - b.z).lpNorm<Eigen::Infinity>(), (a.p - b.p).lpNorm<Eigen::Infinity>());
      worst = std::max(worst, d);
      EXPECT_LE(d, 1e-9) << sn << " vs " << on;
    }
  RecordProperty("worst_difference", std::to_string(worst));
  EXPECT_GT((sundials[0].second.z - z).norm(), 1e-3);  // the particles did move
}

INSTANTIATE_TEST_SUITE_P(GoldenWeights, WorldModelReference,
                         ::testing::Combine(::testing::Values("tiny", "default"),
                                            ::testing::Values(reference::ModelKind::stated,
                                                              reference::ModelKind::hamiltonian)),
                         [](const auto& info) {
                           return std::get<0>(info.param) + "_" + reference::to_string(std::get<1>(info.param));
                         });

}  // namespace
}  // namespace cwm
