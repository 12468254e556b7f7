// Reverse-mode derivatives of the geometry functions, the integrator sub-steps and the loss
// terms against Jet forward mode and central finite differences on random directions.
#include <gtest/gtest.h>

#include "geometry/poincare_backward.hpp"
#include "grad/rollout_tape.hpp"
#include "grad/segment_tape.hpp"
#include "integrators/substeps/drift.hpp"
#include "integrators/substeps/drift_backward.hpp"
#include "integrators/substeps/rotation.hpp"
#include "integrators/substeps/rotation_backward.hpp"
#include "integrators/substeps/thermostat.hpp"
#include "integrators/substeps/thermostat_backward.hpp"
#include "losses/laplacian.hpp"
#include "loss_terms/terms.hpp"
#include "grad_check.hpp"

namespace cwm::test {
namespace {

template <class X>
using ScalarOf = typename std::decay_t<X>::value_type::Scalar;

class Primitives : public ::testing::TestWithParam<int> {  // the dimension D
 protected:
  std::mt19937_64 rng{1234 + uint64_t(GetParam())};
  Index D = GetParam(), B = 7;
};

TEST_P(Primitives, MobiusAdd) {
  const Mat<double> x = random_ball_points(B, D, rng), y = random_ball_points(B, D, rng), g = random_matrix(B, D, rng);
  Mat<double> dx = Mat<double>::Zero(B, D), dy = dx;
  geom::mobius_add_vjp(x, y, g, &dx, &dy);
  auto f = [&](const auto& v) { return contract(geom::mobius_add(v[0], v[1]), g); };
  EXPECT_TRUE(gradient_agrees(f, {x, y}, {dx, dy}, rng));
}

TEST_P(Primitives, Distance) {
  Mat<double> x = random_ball_points(B, D, rng, 0.95), y = random_ball_points(B, D, rng, 0.95);
  y.row(0) = x.row(0) * 1.000001;  // |(-x) + y| below the 1e-5 clamp: no gradient there
  const Mat<double> dd = random_matrix(B, 1, rng);
  Mat<double> dx = Mat<double>::Zero(B, D), dy = dx;
  geom::distance_vjp(x, y, Vec<double>(dd.col(0)), &dx, &dy);
  EXPECT_EQ(dx.row(0).norm(), 0.0);
  auto f = [&](const auto& v) { return contract(Mat<ScalarOf<decltype(v)>>(geom::distance(v[0], v[1])), dd); };
  EXPECT_TRUE(gradient_agrees(f, {x, y}, {dx, dy}, rng));
}

TEST_P(Primitives, ConformalFactorLambdaInvSqAndGInv) {
  const Mat<double> z = random_ball_points(B, D, rng, 0.99), c = random_matrix(B, 1, rng);
  Mat<double> d1 = Mat<double>::Zero(B, D), d2 = d1, d3 = d1;
  geom::conformal_factor_vjp(z, Vec<double>(c.col(0)), d1);
  geom::lambda_inv_sq_vjp(z, Vec<double>(c.col(0)), d2);
  geom::g_inv_vjp(z, Vec<double>(c.col(0)), d3);
  auto f1 = [&](const auto& v) { return contract(Mat<ScalarOf<decltype(v)>>(geom::conformal_factor(v[0])), c); };
  auto f2 = [&](const auto& v) { return contract(Mat<ScalarOf<decltype(v)>>(geom::lambda_inv_sq(v[0])), c); };
  auto f3 = [&](const auto& v) { return contract(Mat<ScalarOf<decltype(v)>>(geom::g_inv(v[0])), c); };
  EXPECT_TRUE(gradient_agrees(f1, {z}, {d1}, rng));
  EXPECT_TRUE(gradient_agrees(f2, {z}, {d2}, rng));
  EXPECT_TRUE(gradient_agrees(f3, {z}, {d3}, rng));
}

TEST_P(Primitives, ExpMapAndChristoffel) {
  const Mat<double> z = random_ball_points(B, D, rng, 0.9), v = random_matrix(B, D, rng, 0.3), g = random_matrix(B, D, rng);
  Mat<double> dz = Mat<double>::Zero(B, D), dv = dz, cz = dz, cv = dz;
  geom::exp_map_vjp(z, v, g, &dz, &dv);
  geom::christoffel_vjp(z, v, g, &cz, &cv);
  auto fe = [&](const auto& x) { return contract(geom::exp_map(x[0], x[1]), g); };
  auto fc = [&](const auto& x) { return contract(geom::christoffel(x[0], x[1]), g); };
  EXPECT_TRUE(gradient_agrees(fe, {z, v}, {dz, dv}, rng));
  EXPECT_TRUE(gradient_agrees(fc, {z, v}, {cz, cv}, rng));
}

TEST_P(Primitives, ProjectToBallInsideAndOutside) {
  Mat<double> z = random_ball_points(B, D, rng, 0.9);
  z.topRows(3) *= 1.5;  // some rows outside the 0.99 radius: the clamp is active there
  const Mat<double> g = random_matrix(B, D, rng);
  Mat<double> dz = Mat<double>::Zero(B, D);
  geom::project_to_ball_vjp(z, g, dz);
  auto f = [&](const auto& x) { return contract(geom::project_to_ball(x[0]), g); };
  EXPECT_TRUE(gradient_agrees(f, {z}, {dz}, rng));
}

TEST_P(Primitives, Squash) {
  const Mat<double> y = random_matrix(B, D, rng, 3.0), g = random_matrix(B, D, rng);
  Mat<double> dy = Mat<double>::Zero(B, D);
  geom::squash_rows_vjp(y, 1.7, g, dy);
  auto f = [&](const auto& x) {
    auto w = x[0];
    squash_rows(w, 1.7);
    return contract(w, g);
  };
  EXPECT_TRUE(gradient_agrees(f, {y}, {dy}, rng));
}

// ---- integrator sub-steps ----------------------------------------------------------------------

TEST_P(Primitives, SeedDriftWithAndWithoutVelocityBound) {
  for (double V_alg : {0.0, 1.5}) {
    const Mat<double> z = random_ball_points(B, D, rng, 0.95), p = random_matrix(B, D, rng, 20.0), g = random_matrix(B, D, rng);
    Mat<double> dz = Mat<double>::Zero(B, D), dp = dz;
    drift_seed_backward(z, p, 0.02, V_alg, g, dz, dp);
    auto f = [&](const auto& x) {
      auto zz = x[0];
      drift_seed(zz, x[1], 0.02, V_alg, Metric::Poincare);
      return contract(zz, g);
    };
    EXPECT_TRUE(gradient_agrees(f, {z, p}, {dz, dp}, rng)) << "V_alg " << V_alg;
  }
}

TEST_P(Primitives, BorisReferenceRotation) {
  const Mat<double> z = random_ball_points(B, D, rng, 0.9), p = random_matrix(B, D, rng, 5.0), g = random_matrix(B, D, rng);
  Mat<double> F = random_matrix(B, D * D, rng, 3.0);
  for (Index b = 0; b < B; ++b)  // antisymmetric, as the curl field's output
    for (Index i = 0; i < D; ++i)
      for (Index j = 0; j <= i; ++j) F(b, i * D + j) = i == j ? 0.0 : -F(b, j * D + i);
  Mat<double> dp = Mat<double>::Zero(B, D), dz = dp, dF = Mat<double>::Zero(B, D * D);
  boris_backward(z, F, p, 0.05, 0.7, g, dp, dz, dF);
  auto f = [&](const auto& x) {
    auto pp = x[1];
    rotate(pp, x[0], x[2], 0.05, 0.7, RotationVariant::BorisReference, Metric::Poincare);
    return contract(pp, g);
  };
  EXPECT_TRUE(gradient_agrees(f, {z, p, F}, {dz, dp, dF}, rng));
}

TEST_P(Primitives, ThermostatWithAndWithoutConformalCap) {
  for (double cf_max : {0.0, 2.5}) {
    const Mat<double> z = random_ball_points(B, D, rng, 0.9), p = random_matrix(B, D, rng), g = random_matrix(B, D, rng);
    const Mat<double> xi = random_matrix(B, D, rng, 2.0);
    const OUCoefficients ou = ou_coefficients(1.0, 0.05, 0.1);
    Mat<double> dp = Mat<double>::Zero(B, D), dz = dp;
    thermostat_backward(z, xi, ou, cf_max, g, dp, dz);
    auto f = [&](const auto& x) {
      using T = ScalarOf<decltype(x)>;
      TensorNoise<T> noise(std::vector<double>(xi.data(), xi.data() + xi.size()), B, D);
      auto pp = x[1];
      thermostat(pp, x[0], ou, cf_max, Metric::Poincare, noise);
      return contract(pp, g);
    };
    EXPECT_TRUE(gradient_agrees(f, {z, p}, {dz, dp}, rng)) << "cf_max " << cf_max;
  }
}

TEST_P(Primitives, SoftmaxRows) {
  const Mat<double> x = random_matrix(B, D, rng, 3.0), g = random_matrix(B, D, rng);
  Mat<double> dx = Mat<double>::Zero(B, D);
  grad::softmax_rows_backward(softmax_rows(x), g, dx);
  auto f = [&](const auto& v) { return contract(softmax_rows(v[0]), g); };
  EXPECT_TRUE(gradient_agrees(f, {x}, {dx}, rng));
}

// ---- loss terms ---------------------------------------------------------------------------------

TEST_P(Primitives, LossTerms) {
  const Index H = 3, K = 4;
  const Mat<double> z = random_ball_points(B * H, D, rng, 0.9), zt = random_ball_points(B * H, D, rng, 0.9);
  const Mat<double> zs = loss::unflatten_steps(z, B), zts = loss::unflatten_steps(zt, B);
  const Mat<double> p = random_matrix(B, H * D, rng, 4.0), logits = random_matrix(B, H * K, rng, 2.0), phi = random_matrix(B, H, rng);
  std::vector<int> targets;
  for (Index i = 0; i < B * H; ++i) targets.push_back(int(i % K));
  {
    Mat<double> dz = Mat<double>::Zero(B, H * D);
    loss::geodesic_vjp(zs, zts, D, 1.3, dz);
    auto f = [&](const auto& v) { using T = ScalarOf<decltype(v)>; return T(1.3) * loss::geodesic(v[0], cast<T>(zts), D); };
    EXPECT_TRUE(gradient_agrees(f, {zs}, {dz}, rng)) << "geodesic";
  }
  {
    Mat<double> dl = Mat<double>::Zero(B, H * K);
    loss::cross_entropy_vjp(logits, targets, K, 0.5, dl);
    auto f = [&](const auto& v) { using T = ScalarOf<decltype(v)>; return T(0.5) * loss::cross_entropy(v[0], targets, K); };
    EXPECT_TRUE(gradient_agrees(f, {logits}, {dl}, rng)) << "cross entropy";
  }
  {
    Mat<double> dz = Mat<double>::Zero(B, H * D), dp = dz;
    loss::momentum_reg_vjp(zs, p, D, 2.0, dz, dp);
    auto f = [&](const auto& v) { using T = ScalarOf<decltype(v)>; return T(2.0) * loss::momentum_reg(v[0], v[1], D); };
    EXPECT_TRUE(gradient_agrees(f, {zs, p}, {dz, dp}, rng)) << "momentum reg";
  }
  {
    Mat<double> dz = Mat<double>::Zero(B, H * D), dp = dz, dphi = Mat<double>::Zero(B, H);
    loss::horizon_energy_variance_vjp(zs, p, phi, D, 0.7, dz, dp, dphi);
    auto f = [&](const auto& v) { using T = ScalarOf<decltype(v)>; return T(0.7) * loss::horizon_energy_variance(v[0], v[1], v[2], D); };
    EXPECT_TRUE(gradient_agrees(f, {zs, p, phi}, {dz, dp, dphi}, rng)) << "horizon energy variance";
  }
  {
    const Mat<double> E = random_matrix(B, 5, rng);
    Mat<double> dE = Mat<double>::Zero(B, 5);
    loss::mean_row_variance_vjp(E, 1.1, dE);
    auto f = [&](const auto& v) { using T = ScalarOf<decltype(v)>; return T(1.1) * loss::mean_row_variance(v[0]); };
    EXPECT_TRUE(gradient_agrees(f, {E}, {dE}, rng)) << "sub-step energy variance";
    Mat<double> dh = Mat<double>::Zero(B, 5);
    loss::mean_square_vjp(E, 0.3, dh);
    auto g = [&](const auto& v) { using T = ScalarOf<decltype(v)>; return T(0.3) * loss::mean_square(v[0]); };
    EXPECT_TRUE(gradient_agrees(g, {E}, {dh}, rng)) << "hodge mean square";
  }
}

// The Hutchinson estimator is exact for a quadratic V = c |z|^2 + <a, z> (Rademacher probes see
// the Hessian 2c I exactly and central differences are exact): Lap_G V = (o/2)^2 (2 c D + (D-2) (2/o)
// (2 c |z|^2 + <a, z>)) with o = 1 - |z|^2.
TEST_P(Primitives, LaplacianIsExactForQuadratics) {
  const Mat<double> z = random_ball_points(B, D, rng, 0.9), a = random_matrix(1, D, rng);
  const double c = 0.8;
  std::vector<Mat<double>> probes;
  for (int k = 0; k < 3; ++k) probes.push_back(random_matrix(B, D, rng).unaryExpr([](double x) { return x < 0 ? -1.0 : 1.0; }));
  auto V = [&](const Mat<double>& pts) {
    Vec<double> v(pts.rows());
    for (Index i = 0; i < pts.rows(); ++i) v(i) = c * pts.row(i).squaredNorm() + pts.row(i).dot(a.row(0));
    return v;
  };
  const auto est = loss::hyperbolic_laplacian<double>(V, z, probes);
  for (Index b = 0; b < B; ++b) {
    const double r2 = z.row(b).squaredNorm(), o = 1 - r2;
    const double want = (o / 2) * (o / 2) * (2 * c * double(D) + double(D - 2) * (2 / o) * (2 * c * r2 + z.row(b).dot(a.row(0))));
    EXPECT_NEAR(est.laplacian(b), want, 1e-7 * std::max(1.0, std::abs(want)));
    EXPECT_NEAR(est.value(b), V(Mat<double>(z.row(b)))(0), 1e-15);
  }
}

TEST_P(Primitives, LaplacianCombinationReverse) {
  const Mat<double> z = random_ball_points(B, D, rng, 0.9);
  const Index n = 3;
  const Mat<double> Vall = random_matrix((2 * n + 3) * B, 1, rng), gl = random_matrix(B, 1, rng), gv = random_matrix(B, 1, rng);
  Vec<double> dV = Vec<double>::Zero(Vall.rows());
  loss::laplacian_from_stencil_vjp(z, n, 1e-3, Vec<double>(gl.col(0)), Vec<double>(gv.col(0)), dV);
  auto f = [&](const auto& v) {
    using T = ScalarOf<decltype(v)>;
    const auto est = loss::laplacian_from_stencil(cast<T>(z), Vec<T>(v[0].col(0)), n, 1e-3);
    return contract(Mat<T>(est.laplacian), gl) + contract(Mat<T>(est.value), gv);
  };
  // The combination is linear in V with coefficients ~1/eps^2: the finite difference is exact up to rounding.
  EXPECT_TRUE(gradient_agrees(f, {Vall}, {Mat<double>(dV)}, rng, 3, 1e-9, 1e-4));
}

INSTANTIATE_TEST_SUITE_P(Dimensions, Primitives, ::testing::Values(3, 6), [](const auto& info) { return std::string("D") + std::to_string(info.param); });

}  // namespace
}  // namespace cwm::test
