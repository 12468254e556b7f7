// The drift variants (integrators/substeps/drift.hpp) and the thermostat: the geodesic drift is
// the exact flow of 1/2 lambda^-2 |p|^2 (p = lambda^2 dz/dt, energy kept, a one-parameter group,
// equal to an ODE solution of the hamiltonian model), the seed drift is the reference formula,
// and the metric-factor choice is what it says.
#include <gtest/gtest.h>

#include <random>

#include "integrators/fields/field_spec.hpp"
#include "integrators/reference/solvers.hpp"
#include "integrators/substeps/ball_rows.hpp"
#include "integrators/substeps/drift.hpp"
#include "integrators/substeps/thermostat.hpp"

namespace cwm {
namespace {

const Geometry kExact{Metric::Poincare, MetricFactors::Exact};
const Geometry kReference{Metric::Poincare, MetricFactors::Reference};

// B points with radii in [0.05, 0.85] and momenta of norm up to 2.
void random_state(Index B, Index D, unsigned seed, Mat<double>& z, Mat<double>& p) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  z.resize(B, D), p.resize(B, D);
  for (Index k = 0; k < z.size(); ++k) z.data()[k] = n01(rng), p.data()[k] = n01(rng);
  for (Index b = 0; b < B; ++b) {
    z.row(b) *= (0.05 + 0.8 * u(rng)) / z.row(b).norm();
    p.row(b) *= 2.0 * u(rng) / p.row(b).norm();
  }
}

double kinetic(const Mat<double>& z, const Mat<double>& p, Index b) {
  const double o = (1 - z.row(b).squaredNorm()) / 2;
  return 0.5 * o * o * p.row(b).squaredNorm();
}

// Near the boundary the drift overshoots radius 0.99 and is projected back: the kinetic energy
// at the projected point is still K0 (scaling p by lambda at the unprojected point would multiply
// K by (lambda(z1) / lambda(0.99))^2 per step), and long outward pushes stay finite.
TEST(GeodesicDrift, KeepsTheKineticEnergyWhenTheProjectionActs) {
  Mat<double> z(3, 4), p(3, 4);
  z << 0.95, 0, 0, 0, 0, 0.9, 0.1, 0, 0.5, 0.5, 0.5, 0.4;
  p << 400, 10, 0, 0, 0, 300, 0, 0, 1e3, 1e3, 1e3, 1e3;
  const Mat<double> z0 = z, p0 = p;
  drift_geodesic(z, p, 0.5, 0.0, kExact);
  for (Index b = 0; b < z.rows(); ++b) {
    EXPECT_NEAR(z.row(b).norm(), 0.99, 1e-14) << b;  // every row was projected
    EXPECT_NEAR(kinetic(z, p, b), kinetic(z0, p0, b), 1e-12 * kinetic(z0, p0, b)) << b;
  }
  // Repeated outward drifts at the clamp keep |p| fixed instead of growing it.
  Mat<double> zc = z, pc = p;
  for (int k = 0; k < 1000; ++k) drift_geodesic(zc, pc, 0.5, 0.0, kExact);
  EXPECT_TRUE(zc.allFinite() && pc.allFinite());
  for (Index b = 0; b < z.rows(); ++b) EXPECT_NEAR(pc.row(b).norm(), p.row(b).norm(), 1e-9 * p.row(b).norm()) << b;
}

TEST(GeodesicDrift, MomentumIsLambdaSquaredTimesVelocity) {
  Mat<double> z0, p0;
  random_state(6, 5, 1, z0, p0);
  const double tau = 0.37, d = 1e-5;
  Mat<double> z = z0, p = p0, zp = z0, pp = p0, zm = z0, pm = p0;
  drift_geodesic(z, p, tau, 0.0, kExact);
  drift_geodesic(zp, pp, tau + d, 0.0, kExact);
  drift_geodesic(zm, pm, tau - d, 0.0, kExact);
  for (Index b = 0; b < z.rows(); ++b) {
    const RowVec<double> zdot = (zp.row(b) - zm.row(b)) / (2 * d);
    const double lambda = 2 / (1 - z.row(b).squaredNorm());
    EXPECT_LE((lambda * lambda * zdot - p.row(b)).norm(), 1e-8 * (1 + p.row(b).norm())) << b;
    // and the initial velocity is lambda0^-2 p0 (the flow starts where it should)
    Mat<double> zs = z0, ps = p0;
    drift_geodesic(zs, ps, d, 0.0, kExact);
    const double o = (1 - z0.row(b).squaredNorm()) / 2;
    EXPECT_LE(((zs.row(b) - z0.row(b)) / d - o * o * p0.row(b)).norm(), 1e-4 * (1 + p0.row(b).norm())) << b;
  }
}

TEST(GeodesicDrift, KeepsTheKineticEnergyAndIsAGroup) {
  Mat<double> z0, p0;
  random_state(10, 7, 2, z0, p0);
  Mat<double> z = z0, p = p0;
  drift_geodesic(z, p, 0.8, 0.0, kExact);
  for (Index b = 0; b < z.rows(); ++b) EXPECT_NEAR(kinetic(z, p, b), kinetic(z0, p0, b), 1e-14 * (1 + kinetic(z0, p0, b)));
  // 0.3 then 0.5 is 0.8 at once, and -0.8 undoes it.
  Mat<double> z2 = z0, p2 = p0;
  drift_geodesic(z2, p2, 0.3, 0.0, kExact);
  drift_geodesic(z2, p2, 0.5, 0.0, kExact);
  EXPECT_LE((z2 - z).lpNorm<Eigen::Infinity>(), 1e-13);
  EXPECT_LE((p2 - p).lpNorm<Eigen::Infinity>(), 1e-12);
  drift_geodesic(z2, p2, -0.8, 0.0, kExact);
  EXPECT_LE((z2 - z0).lpNorm<Eigen::Infinity>(), 1e-13);
  EXPECT_LE((p2 - p0).lpNorm<Eigen::Infinity>(), 1e-12);
  // The position is the exact exponential map, so the exp drift (exact factors) moves z the same way.
  Mat<double> ze = z0, pe = p0;
  drift_exp(ze, pe, 0.8, 0.0, kExact);
  EXPECT_LE((ze - z).lpNorm<Eigen::Infinity>(), 1e-14);
  EXPECT_EQ(pe, p0);
}

TEST(GeodesicDrift, IsTheFlowOfTheHamiltonianModelWithoutForces) {
  const int D = 4;
  Mat<double> z0, p0;
  random_state(5, D, 3, z0, p0);
  const auto field = fields::make_field<double>("harmonic:omega=0", D);
  const reference::ContinuousModel model(*field, {reference::ModelKind::hamiltonian, reference::MetricKind::poincare, 0.0, 0.0});
  const auto sol = reference::solve(model, "cvode-adams", z0, p0, 0.9, 1e-12, 1e-12);
  Mat<double> z = z0, p = p0;
  drift_geodesic(z, p, 0.9, 0.0, kExact);
  EXPECT_LE((z - sol.z).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LE((p - sol.p).lpNorm<Eigen::Infinity>(), 1e-9);
}

TEST(GeodesicDrift, GyrationIsTheGyroassociativeRotation) {
  // gyr[a, b] c = -(a (+) b) (+) (a (+) (b (+) c)), with exact Mobius addition.
  Mat<double> x, y;
  random_state(4, 6, 4, x, y);
  for (Index k = 0; k + 2 < x.rows(); ++k) {
    const RowVec<double> a = x.row(k), b = x.row(k + 1), c = 0.3 * y.row(k + 2).normalized();
    RowVec<double> bc(6), abc(6), ab(6), want(6), got(6);
    ball::mobius_add<double>(b, c, bc, true);
    ball::mobius_add<double>(a, bc, abc, true);
    ball::mobius_add<double>(a, b, ab, true);
    ball::mobius_add<double>(RowVec<double>(-ab), abc, want, true);
    ball::gyration<double>(a, b, c, got);
    EXPECT_LE((got - want).norm(), 1e-14);
    EXPECT_NEAR(got.norm(), c.norm(), 1e-15);
  }
}

TEST(GeodesicDrift, SquashesTheSpeedAndIsStraightOnTheFlatMetric) {
  Mat<double> z0, p0;
  random_state(4, 3, 5, z0, p0);
  Mat<double> z = z0, p = p0;
  drift_geodesic(z, p, 0.5, 0.0, Metric::Flat);
  EXPECT_LE((z - (z0 + 0.5 * p0)).lpNorm<Eigen::Infinity>(), 1e-16);
  EXPECT_EQ(p, p0);
  // V_alg: the distance travelled is that of the squashed speed.
  const double V = 0.05;
  Mat<double> zs = z0, ps = p0;
  drift_geodesic(zs, ps, 0.5, V, kExact);
  for (Index b = 0; b < z0.rows(); ++b) {
    const double lam = 2 / (1 - z0.row(b).squaredNorm()), v = p0.row(b).norm() / (lam * lam);
    RowVec<double> d(3);
    ball::mobius_add<double>(RowVec<double>(-z0.row(b)), zs.row(b), d, true);
    const double travelled = 2 * std::atanh(d.norm());  // the exact hyperbolic distance
    EXPECT_NEAR(travelled, 0.5 * lam * V * v / (V + v), 1e-12);
    EXPECT_NEAR(kinetic(zs, ps, b), kinetic(z0, p0, b), 1e-14);
  }
}

// Under the risk-adaptive metric the geodesic drift is the exact flow of the frozen metric
// (lambda s)^2: per row, the base flow over tau / s^2, the adapted kinetic energy kept; s = 1 is the
// unscaled drift bit for bit.
TEST(GeodesicDrift, UnderTheRiskMetricIsTheBaseFlowOverTauOverSSquared) {
  const Index B = 6, D = 3;
  Mat<double> z0, p0;
  random_state(B, D, 11, z0, p0);
  Vec<double> s(B);
  s << 1.0, 1.5, 2.0, 3.0, 1.1, 7.0;
  const double tau = 0.3;
  Mat<double> z = z0, p = p0;
  drift_geodesic(z, p, tau, 0.0, kExact, &s);
  for (Index b = 0; b < B; ++b) {
    Mat<double> zb = z0.row(b), pb = p0.row(b);
    drift_geodesic(zb, pb, tau / (s(b) * s(b)), 0.0, kExact);
    EXPECT_LT((z.row(b) - zb).norm(), 1e-14) << b;
    EXPECT_LT((p.row(b) - pb).norm(), 1e-13 * pb.norm()) << b;
    EXPECT_NEAR(kinetic(z, p, b) / (s(b) * s(b)), kinetic(z0, p0, b) / (s(b) * s(b)), 1e-12 * kinetic(z0, p0, b)) << b;
  }
  const Vec<double> one = Vec<double>::Ones(B);
  for (double V_alg : {0.0, 0.7}) {
    Mat<double> za = z0, pa = p0, zu = z0, pu = p0;
    drift(za, pa, tau, DriftVariant::Geodesic, V_alg, kExact, &one);
    drift(zu, pu, tau, DriftVariant::Geodesic, V_alg, kExact);
    EXPECT_EQ(za, zu) << V_alg;
    EXPECT_EQ(pa, pu) << V_alg;
  }
}

TEST(SeedDrift, IsTheReferenceFormula) {
  // REFERENCE.md 4 step 3 with the batch geometry of geometry/poincare.hpp.
  Mat<double> z0, p0;
  random_state(12, 16, 6, z0, p0);
  z0.row(0) *= 0.985 / z0.row(0).norm();  // where the projection clamps
  for (const double V_alg : {0.0, 1.5}) {
    const double tau = 0.005;
    const Mat<double> v = geom::scale_rows(geom::lambda_inv_sq(z0), p0);
    Mat<double> w = v - (tau / 2) * geom::christoffel(z0, v);
    if (V_alg > 0) squash_rows(w, V_alg);
    const Mat<double> want = geom::project_to_ball(geom::exp_map(z0, Mat<double>(tau * w)));
    Mat<double> z = z0, p = p0;
    drift_seed(z, p, tau, V_alg, kReference);
    EXPECT_LE((z - want).lpNorm<Eigen::Infinity>(), 2e-16) << V_alg;  // the same formula, reordered
    EXPECT_EQ(p, p0);
  }
}

TEST(MetricFactors, ExactAndReferenceDifferByTheEpsilons) {
  Mat<double> z0, p0;
  random_state(8, 4, 7, z0, p0);
  // lambda^-2: ((1 - r^2)/2)^2 exactly, 1/(lambda^2 + 1e-6) with the reference's clamps.
  for (Index b = 0; b < z0.rows(); ++b) {
    const double r2 = z0.row(b).squaredNorm(), o = (1 - r2) / 2;
    EXPECT_DOUBLE_EQ(inverse_metric_at(r2, kExact), o * o);
    EXPECT_EQ(inverse_metric_at(r2, kReference), geom::lambda_inv_sq(Mat<double>(z0.row(b)))(0));
    EXPECT_EQ(conformal_at(r2, kReference), geom::conformal_factor(Mat<double>(z0.row(b)))(0));
    EXPECT_EQ(inverse_metric_at(r2, Metric::Flat), 1.0);
  }
  // The reference's Mobius epsilon moves every point by ~1e-5 |z| per drift, even with p = 0.
  Mat<double> z = z0, p = Mat<double>::Zero(z0.rows(), z0.cols());
  drift_seed(z, p, 0.01, 0.0, kReference);
  EXPECT_NEAR((z - z0).row(0).norm(), 1e-5 * z0.row(0).norm(), 1e-9);
  Mat<double> ze = z0;
  drift_seed(ze, p, 0.01, 0.0, kExact);
  EXPECT_EQ(ze, z0);
}

TEST(EuclideanDrift, MovesAlongTheContravariantVelocity) {
  Mat<double> z0, p0;
  random_state(3, 3, 8, z0, p0);
  Mat<double> z = z0, p = p0;
  drift_euclidean(z, p, 0.01, 0.0, kExact);
  for (Index b = 0; b < 3; ++b) {
    const double o = (1 - z0.row(b).squaredNorm()) / 2;
    EXPECT_LE((z.row(b) - z0.row(b) - 0.01 * o * o * p0.row(b)).norm(), 1e-16);
  }
  EXPECT_EQ(p, p0);
}

// Counts the draws asked for.
class CountingNoise final : public NoiseSource<double> {
 public:
  void normal(Mat<double>& xi) override {
    ++calls;
    xi.setOnes();
  }
  int calls = 0;
};

TEST(Thermostat, ExactOrnsteinUhlenbeckAndNoDrawsWithoutNoise) {
  Mat<double> z0, p0;
  random_state(4, 3, 9, z0, p0);
  CountingNoise noise;
  Mat<double> p = p0;
  const OUCoefficients c = ou_coefficients(2.0, 0.1, 0.3);
  EXPECT_DOUBLE_EQ(c.c1, std::exp(-0.2));
  EXPECT_DOUBLE_EQ(c.c2, std::sqrt((1 - std::exp(-0.4)) * 0.3));
  thermostat(p, z0, c, 0.0, kExact, noise);
  EXPECT_EQ(noise.calls, 1);
  for (Index b = 0; b < 4; ++b) {
    const double lam = 2 / (1 - z0.row(b).squaredNorm());
    EXPECT_LE((p.row(b) - (c.c1 * p0.row(b) + c.c2 * lam * RowVec<double>::Ones(3))).norm(), 1e-14);
  }
  // With the conformal cap: c = cf_max tanh(lambda / cf_max).
  p = p0;
  thermostat(p, z0, c, 2.5, kExact, noise);
  const double lam0 = 2 / (1 - z0.row(0).squaredNorm()), capped = 2.5 * std::tanh(lam0 / 2.5);
  EXPECT_LE((p.row(0) - (c.c1 * p0.row(0) + c.c2 * capped * RowVec<double>::Ones(3))).norm(), 1e-14);
  // T_c = 0: friction only, no draw.
  p = p0;
  thermostat(p, z0, ou_coefficients(2.0, 0.1, 0.0), 0.0, kExact, noise);
  EXPECT_EQ(noise.calls, 2);
  EXPECT_LE((p - std::exp(-0.2) * p0).lpNorm<Eigen::Infinity>(), 1e-16);
}

}  // namespace
}  // namespace cwm
