// The synthetic-data teacher (data/teacher.hpp): deterministic given the seed, every point in the
// ball, labels = nearest center, router weights = softmax(-d / tau), jumps at the asked rate,
// and the control linear in the action.
#include <gtest/gtest.h>

#include "data/teacher.hpp"
#include "geometry/poincare.hpp"
#include "integrators/fields/analytic.hpp"

namespace cwm::test {
namespace {

ModelConfig config() {
  ModelConfig c;
  c.latent_dim = 5, c.action_dim = 3, c.num_charts = 4, c.d_model = 8;
  return c;
}

data::LatentDataset make(std::uint64_t seed, double jump = 0.05, Index S = 40, Index T = 12) {
  const ModelConfig c = config();
  fields::HyperbolicDriveField<double> f(c.latent_dim, 0.5);
  data::TeacherOptions o;
  o.sequences = S, o.length = T, o.seed = seed, o.jump_probability = jump;
  return data::generate_teacher_data(f, c, data::step_params_of(c), o);
}

TEST(Teacher, IsDeterministicGivenTheSeed) {
  const auto a = make(1), b = make(1), c = make(2);
  EXPECT_EQ(a.z_all, b.z_all);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.K_all, b.K_all);
  EXPECT_NE(a.z_all, c.z_all);
  EXPECT_NE(a.chart_centers, c.chart_centers);
  // More sequences do not change the first ones' actions, starts or centers (counter-based draws).
  const auto more = make(1, 0.05, 60);
  EXPECT_EQ(more.chart_centers, a.chart_centers);
  EXPECT_EQ(Mat<double>(more.actions.topRows(40)), a.actions);
  EXPECT_EQ(Mat<double>(more.z_all.topRows(40).leftCols(5)), Mat<double>(a.z_all.leftCols(5)));
}

TEST(Teacher, LabelsAreNearestCentersAndRouterWeightsASoftmax) {
  const auto ds = make(3);
  const double tau = data::TeacherOptions{}.router_temperature;
  for (Index s = 0; s < ds.S; ++s)
    for (Index t = 0; t < ds.T; ++t) {
      const Mat<double> z = ds.z_all.block(s, t * ds.D, 1, ds.D);
      ASSERT_LT(z.norm(), 1.0);
      Vec<double> d(ds.K);
      for (Index k = 0; k < ds.K; ++k) d(k) = geom::distance(z, Mat<double>(ds.chart_centers.row(k)))(0);
      Index best;
      d.minCoeff(&best);
      EXPECT_EQ(ds.label(s, t), best);
      const auto rw = ds.rw_all.block(s, t * ds.K, 1, ds.K);
      EXPECT_NEAR(rw.sum(), 1.0, 1e-12);
      for (Index k = 0; k < ds.K; ++k) EXPECT_NEAR(std::log(rw(0, k) / rw(0, best)), -(d(k) - d(best)) / tau, 1e-9);
    }
  for (Index k = 0; k < ds.K; ++k) EXPECT_NEAR(ds.chart_centers.row(k).norm(), 0.5, 1e-12);
}

TEST(Teacher, JumpsBetweenChartsAtTheAskedRate) {
  // Without jumps consecutive frames are close; with jump probability 1 every frame lands near
  // another center, so the label changes at every transition.
  const auto still = make(4, 0.0);
  const auto jumpy = make(4, 1.0);
  double step_still = 0;
  int changes = 0;
  for (Index s = 0; s < still.S; ++s)
    for (Index t = 0; t + 1 < still.T; ++t) {
      step_still = std::max(step_still, geom::distance(Mat<double>(still.z_all.block(s, t * 5, 1, 5)),
                                                       Mat<double>(still.z_all.block(s, (t + 1) * 5, 1, 5)))(0));
      changes += jumpy.label(s, t) != jumpy.label(s, t + 1);
    }
  EXPECT_LT(step_still, 0.5);
  EXPECT_GT(double(changes) / double(jumpy.S * (jumpy.T - 1)), 0.95);
}

TEST(Teacher, ControlIsLinearInTheAction) {
  const int D = 4;
  fields::HarmonicField<double> base(D, 2.0);
  Mat<double> G(D, 2);
  G << 1, 2, 3, 4, 5, 6, 7, 8;
  data::TeacherField<double> f(base, G, 0.5);
  Mat<double> z(2, D), a(2, 2);
  z << 0.1, 0.2, 0.0, -0.1, 0.3, 0.0, 0.1, 0.2;
  a << 1.0, -1.0, 0.5, 2.0;
  f.set_actions(a);
  FieldValues<double> v;
  f.evaluate(z, v);
  EXPECT_TRUE(v.control.isApprox(0.5 * a * G.transpose(), 1e-15));
  EXPECT_TRUE(v.force.isApprox(4.0 * z, 1e-15));
  EXPECT_EQ(f.name(), "harmonic:omega=2+linear-control:gain=0.5");
}

TEST(Teacher, NoiseSeedChangesOnlyTheThermostatDraws) {
  const ModelConfig c = config();
  fields::HarmonicField<double> f(c.latent_dim, 2.0);
  data::TeacherOptions o;
  o.sequences = 10, o.length = 6, o.seed = 5, o.jump_probability = 0.1;
  const auto a = data::generate_teacher_data(f, c, data::step_params_of(c), o);
  o.noise_seed = 77;
  const auto b = data::generate_teacher_data(f, c, data::step_params_of(c), o);
  EXPECT_EQ(a.chart_centers, b.chart_centers);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(Mat<double>(a.z_all.leftCols(5)), Mat<double>(b.z_all.leftCols(5)));
  EXPECT_NE(Mat<double>(a.z_all.rightCols(5)), Mat<double>(b.z_all.rightCols(5)));
  // Without a thermostat the noise seed has nothing to change.
  ModelConfig cold = c;
  cold.T_c = 0;
  o.noise_seed.reset();
  const auto x = data::generate_teacher_data(f, cold, data::step_params_of(cold), o);
  o.noise_seed = 77;
  EXPECT_EQ(x.z_all, data::generate_teacher_data(f, cold, data::step_params_of(cold), o).z_all);
}

TEST(Teacher, RejectsBadOptions) {
  const ModelConfig c = config();
  fields::HarmonicField<double> f(c.latent_dim);
  data::TeacherOptions o;
  o.length = 1;
  EXPECT_THROW(data::generate_teacher_data(f, c, data::step_params_of(c), o), InputError);
  o = {};
  o.jump_probability = 1.5;
  EXPECT_THROW(data::generate_teacher_data(f, c, data::step_params_of(c), o), InputError);
  fields::HarmonicField<double> wrong(3);
  EXPECT_THROW(data::generate_teacher_data(wrong, c, data::step_params_of(c), data::TeacherOptions{}), InputError);
}

}  // namespace
}  // namespace cwm::test
