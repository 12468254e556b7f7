// Observed order of the splitting schemes against SUNDIALS reference solutions at T_c = 0: BAOAB
// with the geodesic drift on the `hamiltonian` model (friction and curl included), and velocity
// Verlet with gamma = 0, both order 2 +- 0.1. The exact metric factors are essential here: the
// reference's epsilons would put an O(1e-5) floor under the error.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "integrators/fields/field_spec.hpp"
#include "integrators/reference/solvers.hpp"
#include "integrators/schemes/presets.hpp"

namespace cwm {
namespace {

constexpr int kDim = 4;
constexpr double kTEnd = 1.0;
// Force and curl together: the rotation and the kick do not commute.
const char* const kField = "harmonic:omega=1.5+rank2-curl:s=2";

void initial_state(Mat<double>& z, Mat<double>& p) {
  std::mt19937_64 rng(21);
  std::normal_distribution<double> n01;
  const Index B = 6;
  z.resize(B, kDim), p.resize(B, kDim);
  for (Index k = 0; k < z.size(); ++k) z.data()[k] = n01(rng), p.data()[k] = n01(rng);
  for (Index b = 0; b < B; ++b) {
    z.row(b) *= (0.2 + 0.06 * double(b)) / z.row(b).norm();
    p.row(b) *= (0.5 + 0.2 * double(b)) / p.row(b).norm();
  }
}

double fitted_slope(const std::vector<double>& x, const std::vector<double>& y) {
  double mx = 0, my = 0;
  for (size_t k = 0; k < x.size(); ++k) mx += std::log(x[k]), my += std::log(y[k]);
  mx /= double(x.size()), my /= double(x.size());
  double sxy = 0, sxx = 0;
  for (size_t k = 0; k < x.size(); ++k) {
    const double dx = std::log(x[k]) - mx;
    sxy += dx * (std::log(y[k]) - my), sxx += dx * dx;
  }
  return sxy / sxx;
}

// The observed order of `preset` (its default, exact variants) at T_c = 0 against cvode-adams.
double observed_order(const std::string& preset, double gamma, std::vector<double>* errors = nullptr) {
  const auto field = fields::make_field<double>(kField, kDim);
  Mat<double> z0, p0;
  initial_state(z0, p0);
  const reference::ContinuousModel model(
      *field, {reference::ModelKind::hamiltonian, reference::MetricKind::poincare, gamma, 1.0});
  const auto ref = reference::solve(model, "cvode-adams", z0, p0, kTEnd, 1e-12, 1e-12);

  std::vector<double> hs, errs;
  for (const int n : {20, 40, 80, 160}) {
    StepParams par;
    apply_variants(par, find_preset(preset)->variants);
    par.h = kTEnd / n, par.gamma = gamma, par.T_c = 0.0, par.beta_curl = 1.0;
    Stepper<double> s(find_preset(preset)->scheme(), par);
    ZeroNoise<double> noise;
    Mat<double> z = z0, p = p0;
    for (int k = 0; k < n; ++k) s.advance(z, p, *field, noise);
    hs.push_back(par.h);
    errs.push_back(std::max((z - ref.z).lpNorm<Eigen::Infinity>(), (p - ref.p).lpNorm<Eigen::Infinity>()));
  }
  if (errors) *errors = errs;
  return fitted_slope(hs, errs);
}

TEST(SchemeConvergence, BaoabWithGeodesicDriftIsSecondOrderOnTheHamiltonianModel) {
  ASSERT_EQ(find_preset("BAOAB")->variants.drift, DriftVariant::Geodesic);
  std::vector<double> errs;
  const double order = observed_order("BAOAB", 0.5, &errs);
  RecordProperty("baoab_order", std::to_string(order));
  EXPECT_NEAR(order, 2.0, 0.1);
  EXPECT_LT(errs.back(), 1e-3);  // converging to the reference, not to something else
}

TEST(SchemeConvergence, VelocityVerletIsSecondOrderWithoutFriction) {
  std::vector<double> errs;
  const double order = observed_order("VV", 0.0, &errs);
  RecordProperty("vv_order", std::to_string(order));
  EXPECT_NEAR(order, 2.0, 0.1);
  EXPECT_LT(errs.back(), 1e-3);
}

TEST(SchemeConvergence, TheSeedDriftAndFactorsAreNotConsistentWithTheModel) {
  // Contrast: BAOAB with the reference's drift and epsilons stops converging (the Christoffel
  // correction on top of the exponential map and the 1e-5 epsilons, REFERENCE.md 7.5).
  const auto field = fields::make_field<double>(kField, kDim);
  Mat<double> z0, p0;
  initial_state(z0, p0);
  const reference::ContinuousModel model(*field, {reference::ModelKind::hamiltonian, reference::MetricKind::poincare, 0.5, 1.0});
  const auto ref = reference::solve(model, "cvode-adams", z0, p0, kTEnd, 1e-12, 1e-12);
  StepParams par;
  apply_variants(par, reference_variants());
  par.h = kTEnd / 160, par.gamma = 0.5, par.beta_curl = 1.0;
  Stepper<double> s(find_preset("BAOAB")->scheme(), par);
  ZeroNoise<double> noise;
  Mat<double> z = z0, p = p0;
  for (int k = 0; k < 160; ++k) s.advance(z, p, *field, noise);
  EXPECT_GT((z - ref.z).lpNorm<Eigen::Infinity>(), 1e-3);
}

}  // namespace
}  // namespace cwm
