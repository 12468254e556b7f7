// The curl instruments (train/curl_instruments.hpp): a single-plane curl, where every rotation
// variant's turn and norm change are known in closed form; the quantile convention; and that
// observing a rollout leaves it bit for bit what it was.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "integrators/fields/analytic.hpp"
#include "integrators/fields/field_spec.hpp"
#include "integrators/schemes/stepper.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "support/training_fixture.hpp"
#include "train/curl_instruments.hpp"
#include "train/quantile.hpp"

namespace cwm::test {
namespace {

using train::CurlSample;

// The plane field with its plane form hidden: the stepper and the observer take the dense path.
class MatrixOnly final : public ForwardingField<double> {
 public:
  using ForwardingField<double>::ForwardingField;
  const std::vector<CurlPlane>* curl_planes() const override { return nullptr; }
};

// One R sub-step (weight 1, tau = h) of the rank-2 curl S (e_0 e_1^T - e_1 e_0^T) on p = e_0.
std::vector<CurlSample> one_rotation(const Field<double>& field, RotationVariant v, Geometry g, double h, double beta) {
  StepParams par;
  par.h = h, par.beta_curl = beta, par.rotation = v, par.metric = g.metric, par.factors = g.factors;
  Stepper<double> stepper(parse_scheme("R"), par);
  Mat<double> z = Mat<double>::Zero(1, 4), p = Mat<double>::Zero(1, 4);
  p(0, 0) = 1.0;
  ZeroNoise<double> noise;
  std::vector<CurlSample> out;
  stepper.advance(z, p, field, noise, train::CurlObserver<double>(out));
  return out;
}

struct Expected {
  double angle, ratio;
};

// On the plane, T = t J with J^2 = -1 and sum T_ij^2 = 2 t^2, so p = e_0 goes to
//   boris-reference  (1 - s t^2) p + s t J p, s = 2 / (1 + 2 t^2)
//   cayley           a turn by 2 atan t
//   exp              a turn by 2 t (the unsigned angle: acos cos 2t)
Expected closed_form(RotationVariant v, double t) {
  switch (v) {
    case RotationVariant::BorisReference: {
      const double s = 2.0 / (1.0 + 2.0 * t * t), a = 1.0 - s * t * t, b = s * t;
      return {std::atan2(std::abs(b), a), std::hypot(a, b)};
    }
    case RotationVariant::Cayley:
      return {2.0 * std::atan(std::abs(t)), 1.0};
    case RotationVariant::Exp:
      return {std::acos(std::cos(2.0 * t)), 1.0};
    default:
      throw std::logic_error("no closed form in this test");
  }
}

TEST(CurlInstruments, ASinglePlaneCurlTurnsAndScalesAsTheClosedFormSays) {
  const double h = 0.1, beta = 1.0;
  const Geometry flat{Metric::Flat, MetricFactors::Exact}, ball{Metric::Poincare, MetricFactors::Exact};
  for (const double t : {0.01, 0.5, 2.0, 3.0}) {
    for (const Geometry g : {flat, ball}) {
      // c = (h/2) beta lambda^-2: lambda^-2 = 1 flat, ((1 - |z|^2) / 2)^2 = 1/4 at the ball's center.
      const double c = h / 2.0 * beta * (g.flat() ? 1.0 : 0.25);
      const auto plane_field = fields::make_rank2_curl<double>(4, t / c, 0, 1);
      const MatrixOnly dense_field(*plane_field);
      for (const RotationVariant v : {RotationVariant::BorisReference, RotationVariant::Cayley, RotationVariant::Exp}) {
        const Expected want = closed_form(v, t);
        for (const Field<double>* f : {static_cast<const Field<double>*>(plane_field.get()), static_cast<const Field<double>*>(&dense_field)}) {
          const std::vector<CurlSample> got = one_rotation(*f, v, g, h, beta);
          ASSERT_EQ(got.size(), 1u);
          const std::string what = "t " + std::to_string(t) + " variant " + std::to_string(int(v)) + (f == &dense_field ? " dense" : " planes");
          EXPECT_NEAR(got[0].T, std::sqrt(2.0) * t, 1e-14 * t) << what;
          EXPECT_NEAR(got[0].angle, want.angle, 1e-12) << what;
          EXPECT_NEAR(got[0].ratio, want.ratio, 1e-14) << what;
          EXPECT_NEAR(got[0].friction, -std::log(want.ratio) / h, 1e-12) << what;
          EXPECT_EQ(got[0].reflect, want.angle > std::numbers::pi / 2) << what;
        }
      }
    }
  }
  // The cases above include reflections (cayley and exp at t = 2, 3) and a reference map that
  // shrinks p to sqrt(17)/9 of its length at t = 2 without reflecting.
  EXPECT_NEAR(closed_form(RotationVariant::BorisReference, 2.0).ratio, std::sqrt(17.0) / 9.0, 1e-15);
  EXPECT_GT(closed_form(RotationVariant::Cayley, 2.0).angle, std::numbers::pi / 2);
}

TEST(CurlInstruments, NothingIsRecordedWhenTheRotationIsOff) {
  const auto field = fields::make_rank2_curl<double>(4, 3.0);
  StepParams par;
  par.rotation_on = false;
  Stepper<double> stepper(parse_scheme("R"), par);
  Mat<double> z = Mat<double>::Zero(2, 4), p = Mat<double>::Ones(2, 4);
  ZeroNoise<double> noise;
  std::vector<CurlSample> out;
  stepper.advance(z, p, *field, noise, train::CurlObserver<double>(out));
  EXPECT_TRUE(out.empty());
  const train::CurlInstruments s = train::summarize_curl(out);
  for (const auto& [name, v] : s.named()) EXPECT_TRUE(std::isnan(v)) << name;
}

TEST(Quantile, InterpolatesLinearlyBetweenOrderStatistics) {
  // Position (n - 1) q in the sorted sample: numpy's default.
  EXPECT_DOUBLE_EQ(train::quantile({5, 1, 4, 2, 3}, 0.05), 1.2);
  EXPECT_DOUBLE_EQ(train::quantile({5, 1, 4, 2, 3}, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(train::quantile({5, 1, 4, 2, 3}, 0.95), 4.8);
  EXPECT_DOUBLE_EQ(train::quantile({4, 1, 3}, 0.25), 2.0);
  EXPECT_DOUBLE_EQ(train::quantile({4, 1, 3}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(train::quantile({4, 1, 3}, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(train::quantile({7}, 0.3), 7.0);
  EXPECT_TRUE(std::isnan(train::quantile({}, 0.5)));
  EXPECT_THROW(train::quantile({1, 2}, 1.5), std::invalid_argument);
}

TEST(CurlInstruments, SummarizeTakesQuantilesOverEverySample) {
  // T = 0, 1, ..., 100 in scrambled order; ratios 1 - T / 200; every tenth sample reflects.
  std::vector<CurlSample> samples;
  for (int k = 0; k <= 100; ++k) {
    const int i = (37 * k) % 101;
    CurlSample s;
    s.T = i, s.angle = 0.01 * i, s.ratio = 1.0 - i / 200.0, s.friction = 2.0 * i, s.reflect = i % 10 == 0;
    samples.push_back(s);
  }
  const train::CurlInstruments r = train::summarize_curl(samples);
  EXPECT_DOUBLE_EQ(r.T_q05, 5);
  EXPECT_DOUBLE_EQ(r.T_q50, 50);
  EXPECT_DOUBLE_EQ(r.T_q95, 95);
  EXPECT_DOUBLE_EQ(r.T_max, 100);
  EXPECT_DOUBLE_EQ(r.angle_q50, 0.5);
  EXPECT_DOUBLE_EQ(r.angle_q95, 0.95);
  EXPECT_DOUBLE_EQ(r.angle_max, 1.0);
  EXPECT_DOUBLE_EQ(r.ratio_min, 0.5);
  EXPECT_DOUBLE_EQ(r.ratio_q05, 1.0 - 95 / 200.0);  // the ratio falls as T grows
  EXPECT_DOUBLE_EQ(r.ratio_q50, 0.75);
  EXPECT_DOUBLE_EQ(r.ratio_q95, 1.0 - 5 / 200.0);
  EXPECT_DOUBLE_EQ(r.ratio_max, 1.0);
  EXPECT_DOUBLE_EQ(r.friction_q50, 100);
  EXPECT_DOUBLE_EQ(r.friction_q95, 190);
  EXPECT_DOUBLE_EQ(r.reflect_fraction, 11.0 / 101.0);
  // The contract's column order.
  std::vector<std::string> names;
  for (const auto& [n, v] : r.named()) names.push_back(n);
  EXPECT_EQ(names, (std::vector<std::string>{"curl_T_q05", "curl_T_q50", "curl_T_q95", "curl_T_max", "curl_angle_q50",
                                             "curl_angle_q95", "curl_angle_max", "curl_ratio_min", "curl_ratio_q05",
                                             "curl_ratio_q50", "curl_ratio_q95", "curl_ratio_max", "curl_friction_q50",
                                             "curl_friction_q95", "curl_reflect_fraction"}));
}

// A small model in the Phase-2 setup and a batch of teacher data.
struct SmallCase {
  ModelConfig c = small_config();
  Phase2Batch batch;
  SmallCase() {
    c.use_jump = false;
    batch = data::rollout_batch(teacher_data(6, 5, 0.0), {0, 1, 2, 3, 4, 5});
  }
};

TEST(CurlInstruments, ObservingDoesNotChangeTheRollout) {
  const SmallCase s;
  const WorldModel<double> m(s.c, init_params(s.c, 11));
  PhiloxNoise<double> n1(5), n2(5);
  const RolloutOutput<double> plain = rollout(m, s.batch.z0, s.batch.actions, s.batch.rw0, n1);
  std::vector<CurlSample> samples;
  const RolloutOutput<double> observed = rollout(m, s.batch.z0, s.batch.actions, s.batch.rw0, n2, seed_scheme(),
                                                 reference_step_params(m), train::CurlObserver<double>(samples));
  EXPECT_EQ(plain.z_trajectory, observed.z_trajectory);
  EXPECT_EQ(plain.momenta, observed.momenta);
  EXPECT_EQ(plain.energy, observed.energy);
  EXPECT_EQ(n1.calls(), n2.calls());
  // One record per sample and R sub-step: B x H steps of N sub-steps, one R each.
  EXPECT_EQ(samples.size(), size_t(s.batch.B() * plain.H * s.c.n_refine_steps));
  for (const CurlSample& r : samples) EXPECT_GT(r.T, 0.0);
  // The combined evaluation is the plain instruments plus the curl's, from the same rollout.
  PhiloxNoise<double> n3(5), n4(5), n5(5);
  const train::RolloutReadings both = train::evaluate_with_curl(m, s.batch, n3, reference_step_params(m));
  const train::Instruments alone = train::evaluate_instruments(m, s.batch, n4);
  EXPECT_EQ(both.rollout.named(), alone.named());
  const auto curl = train::summarize_curl(train::record_curl(m, s.batch, n5, reference_step_params(m)));
  EXPECT_EQ(both.curl.named(), curl.named());
}

TEST(CurlInstruments, RefuseAModelWithJumps) {
  SmallCase s;
  s.c.use_jump = true;
  const WorldModel<double> m(s.c, init_params(s.c, 11));
  PhiloxNoise<double> noise(5);
  EXPECT_THROW(train::record_curl(m, s.batch, noise, reference_step_params(m)), InputError);
}

}  // namespace
}  // namespace cwm::test
