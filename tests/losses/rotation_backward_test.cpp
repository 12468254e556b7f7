// The reverse pass of the R sub-step (rotation_backward: boris-reference, cayley, exp) and
// of the curl-size penalty's per-sub-step sum, against central finite differences of the forward
// rotate() along random directions in (z, p, F), at small |T| and at |T| ~ 100 (the shipped
// model's regime, results/rotation). F and its directions are antisymmetric, as the curl head's
// output; exp has no Jet forward, so these checks use differences only: the central difference is
// extrapolated (Richardson, steps h and h/2), which leaves an O(h^4) error. The bound asked of
// each random direction is 1e-7 relative to ||grad|| ||d||, one input (z, p or F) at a time.
#include <gtest/gtest.h>

#include "grad/segment_tape.hpp"
#include "grad_check.hpp"
#include "integrators/substeps/rotation.hpp"
#include "integrators/substeps/rotation_backward.hpp"
#include "integrators/substeps/variant_names.hpp"
#include "loss_terms/curl_size.hpp"

namespace cwm::test {
namespace {

constexpr double kTau = 0.01, kBeta = 0.1;  // the default model's h and beta_curl

Mat<double> antisymmetric(Index B, Index D, std::mt19937_64& rng) {
  Mat<double> F = random_matrix(B, D * D, rng);
  for (Index b = 0; b < B; ++b)
    for (Index i = 0; i < D; ++i)
      for (Index j = 0; j <= i; ++j) F(b, i * D + j) = i == j ? 0.0 : -F(b, j * D + i);
  return F;
}

// Each row of F scaled so that ||T_b||_F = t for T = (tau/2) beta lambda^-2(z_b) F_b.
void scale_to_generator_norm(Mat<double>& F, const Mat<double>& z, double t) {
  const Vec<double> li2 = geom::lambda_inv_sq(z);
  for (Index b = 0; b < F.rows(); ++b) F.row(b) *= t / (kTau / 2 * kBeta * li2(b) * F.row(b).norm());
}

// The error of a directional derivative relative to its Cauchy-Schwarz bound ||grad|| ||d||: the
// relative error of the gradient seen along d (a plain |rev - fd| / |rev| would judge rounding
// noise against a directional derivative that happens to cancel to nearly 0).
struct Directional {
  double reverse = 0, fd = 0, bound = 0;
  double rel() const { return std::abs(reverse - fd) / std::max(bound, 1e-300); }
};

// f along x + s d: the reverse directional derivative <grads, d> and the extrapolated central
// difference.
template <class F>
Directional along(const F& f, const std::vector<Mat<double>>& x, const std::vector<Mat<double>>& grads,
                  const std::vector<Mat<double>>& d, double h) {
  Directional r;
  double g2 = 0, d2 = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    r.reverse += (grads[i].array() * d[i].array()).sum();
    g2 += grads[i].squaredNorm(), d2 += d[i].squaredNorm();
  }
  r.bound = std::sqrt(g2 * d2);
  r.fd = richardson_derivative(
      [&](double s) {
        std::vector<Mat<double>> xs = x;
        for (size_t i = 0; i < x.size(); ++i) xs[i] += s * d[i];
        return f(xs);
      },
      h);
  return r;
}

class RotationBackward : public ::testing::TestWithParam<std::tuple<RotationVariant, double>> {
 protected:
  RotationVariant variant = std::get<0>(GetParam());
  double t = std::get<1>(GetParam());  // ||T||_F per row
  std::mt19937_64 rng{77};
  Index B = 5, D = 16;
};

TEST_P(RotationBackward, AgreesWithFiniteDifferences) {
  const Mat<double> z = random_ball_points(B, D, rng, 0.8), p = random_matrix(B, D, rng), g = random_matrix(B, D, rng);
  Mat<double> F = antisymmetric(B, D, rng);
  scale_to_generator_norm(F, z, t);
  Mat<double> dp = Mat<double>::Zero(B, D), dz = dp, dF = Mat<double>::Zero(B, D * D);
  rotation_backward(z, F, p, kTau, kBeta, variant, g, dp, dz, dF);
  // <p+ - p, g> rather than <p+, g>: where p+ hardly depends on z (|T| small, or boris-reference's
  // saturated factor at |T| ~ 100) the differences of <p+, g> would be rounding noise of |p|.
  auto f = [&](const std::vector<Mat<double>>& x) {
    Mat<double> pp = x[1];
    rotate(pp, x[0], x[2], kTau, kBeta, variant, Metric::Poincare);
    return contract(Mat<double>(pp - x[1]), g);
  };
  const Mat<double> dp_change = dp - g;  // the cotangent of p in <p+ - p, g>
  // One input at a time, so a failure says which cotangent is wrong; F's direction is scaled to
  // F's size (entries of order 1e5-1e6 at |T| ~ 100).
  const double f_scale = F.cwiseAbs().maxCoeff();
  double worst = 0;
  for (int k = 0; k < 3; ++k)
    for (int which = 0; which < 3; ++which) {
      std::vector<Mat<double>> d = {Mat<double>::Zero(B, D), Mat<double>::Zero(B, D), Mat<double>::Zero(B, D * D)};
      if (which == 0) d[0] = random_matrix(B, D, rng, 0.1);
      if (which == 1) d[1] = random_matrix(B, D, rng);
      if (which == 2) d[2] = f_scale * antisymmetric(B, D, rng);
      // steps: 1e-3 in z at small |T| (p+ - p is O(|T|), so smaller steps drown in rounding),
      // shrinking with |T| because the turn angle grows with it; F moves by 1e-4 of itself.
      const double h = which == 2 ? 1e-4 : 1e-2 / std::max(1.0, t);
      const Directional r = along(f, {z, p, F}, {dz, dp_change, dF}, d, h);
      worst = std::max(worst, r.rel());
      EXPECT_LT(r.rel(), 1e-7) << to_string(variant) << " |T| = " << t << ", input " << "zpF"[which] << ": reverse "
                               << r.reverse << ", fd " << r.fd;
    }
  std::cout << "  " << to_string(variant) << " |T| = " << t << ": largest relative error " << worst << "\n";
}

INSTANTIATE_TEST_SUITE_P(Variants, RotationBackward,
                         ::testing::Combine(::testing::Values(RotationVariant::BorisReference, RotationVariant::Cayley,
                                                              RotationVariant::Exp),
                                            ::testing::Values(1e-3, 0.3, 100.0)),
                         [](const auto& info) {
                           std::string n = to_string(std::get<0>(info.param)) + "_T" +
                                           std::to_string(int(std::round(1000 * std::get<1>(info.param))));
                           for (char& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

// The row kernels alone, on a general (not antisymmetric) generator at small |T|, so the
// transposes in cayley's (I - T)^-T and exp's L(X^T, .) are exercised where X^T != -X.
TEST(RotationRowBackward, GeneralGenerator) {
  std::mt19937_64 rng(5);
  const Index D = 6;
  const Mat<double> T0 = random_matrix(D, D, rng, 0.4);
  const Vec<double> p = random_matrix(D, 1, rng).col(0), g = random_matrix(D, 1, rng).col(0);
  for (RotationVariant v : {RotationVariant::Cayley, RotationVariant::Exp}) {
    Vec<double> dp = Vec<double>::Zero(D);
    Mat<double> dT = Mat<double>::Zero(D, D);
    if (v == RotationVariant::Cayley) cayley_row_backward(T0, p, g, dp, dT);
    else exp_row_backward(T0, p, g, dp, dT);
    auto f = [&](const std::vector<Mat<double>>& x) {
      const Mat<double>& Tm = x[0];
      const Vec<double> pv = x[1].transpose();
      Vec<double> out;
      if (v == RotationVariant::Cayley) {
        Mat<double> A = -Tm;
        A.diagonal().array() += 1.0;
        out = 2.0 * A.partialPivLu().solve(pv) - pv;
      } else {
        out = Mat<double>(2.0 * Tm).exp() * pv;
      }
      return out.dot(g);
    };
    const Mat<double> p_row = p.transpose(), dp_row = dp.transpose();
    for (int k = 0; k < 3; ++k) {
      const Directional r = along(f, {T0, p_row}, {dT, dp_row}, {random_matrix(D, D, rng), random_matrix(1, D, rng)}, 1e-3);
      EXPECT_LT(r.rel(), 1e-8) << to_string(v) << ": reverse " << r.reverse << ", fd " << r.fd;
    }
  }
}

// The penalty's per-sub-step sum sum_b ||T_b||_F^2 and its reverse pass.
TEST(CurlSizeBackward, AgreesWithFiniteDifferences) {
  std::mt19937_64 rng(11);
  const Index B = 4, D = 5;
  const Mat<double> z = random_ball_points(B, D, rng, 0.8);
  Mat<double> F = antisymmetric(B, D, rng);
  scale_to_generator_norm(F, z, 3.0);
  const double w = 0.7;
  Mat<double> dF = Mat<double>::Zero(B, D * D), dz = Mat<double>::Zero(B, D);
  loss::curl_size_backward(z, F, kTau, kBeta, w, dF, dz);
  EXPECT_NEAR(loss::curl_size_sum(z, F, kTau, kBeta), B * 9.0, 1e-12);
  auto f = [&](const std::vector<Mat<double>>& x) { return w * loss::curl_size_sum(x[0], x[1], kTau, kBeta); };
  for (int k = 0; k < 3; ++k) {
    const Directional r = along(f, {z, F}, {dz, dF}, {random_matrix(B, D, rng, 0.1), F.cwiseAbs().maxCoeff() * antisymmetric(B, D, rng)}, 1e-4);
    EXPECT_LT(r.rel(), 1e-8) << "reverse " << r.reverse << ", fd " << r.fd;
  }
}

TEST(TrainableRotations, NamesAndRefusals) {
  EXPECT_EQ(grad::parse_trainable_rotation("cayley"), RotationVariant::Cayley);
  EXPECT_EQ(grad::parse_trainable_rotation("exp"), RotationVariant::Exp);
  EXPECT_EQ(grad::parse_trainable_rotation("boris-reference"), RotationVariant::BorisReference);
  try {
    grad::parse_trainable_rotation("boris-tan");
    FAIL() << "boris-tan has no reverse pass";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("boris-reference, cayley, exp"), std::string::npos) << e.what();
  }
  StepParams sp;
  sp.rotation = RotationVariant::Naive;
  EXPECT_THROW(grad::step_constants(sp), InputError);
  sp.rotation = RotationVariant::Exp;
  EXPECT_EQ(grad::step_constants(sp).rotation_variant, RotationVariant::Exp);
}

}  // namespace
}  // namespace cwm::test
