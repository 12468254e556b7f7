// The hyperbolic harmonic well on the Poincare ball, Phi = 1/2 kappa rho^2 with rho = 2 atanh|z|
// the geodesic distance from the origin. Unlike a harmonic well in z (bounded on the ball, so
// lambda^D exp(-Phi/T) is not integrable near the boundary), its Boltzmann law
// lambda^D exp(-Phi/T) dz = sinh^(D-1)(rho) exp(-kappa rho^2 / (2T)) d rho dOmega is normalisable:
// the sampling studies measure against it (studies/sampling.cpp, studies/risk_metric.cpp).
#pragma once
#include <cmath>
#include <string>

#include "integrators/fields/analytic.hpp"
#include "core/scalar.hpp"
#include "integrators/fields/field_spec.hpp"

namespace cwm::study {

// grad Phi = kappa rho (2 / (1 - r^2)) z / r. rho / r is smooth at the origin
// (2 (1 + r^2/3 + r^4/5 + ...)), so the force is too.
template <class T>
class HyperbolicWell final : public fields::AnalyticField<T> {
 public:
  HyperbolicWell(int dim, double kappa) : fields::AnalyticField<T>(dim), kappa_(kappa) {}
  Mat<T> potential(const Mat<T>& z) const override {
    Mat<T> phi(z.rows(), 1);
    for (Index b = 0; b < z.rows(); ++b) {
      const T rho = T(2) * atanh_(T(std::sqrt(z.row(b).squaredNorm())));
      phi(b, 0) = T(0.5 * kappa_) * rho * rho;
    }
    return phi;
  }
  Mat<T> gradient(const Mat<T>& z) const override {
    Mat<T> g(z.rows(), z.cols());
    for (Index b = 0; b < z.rows(); ++b) {
      const T r2 = z.row(b).squaredNorm();
      g.row(b) = (T(kappa_) * rho_over_r(r2) * T(2) / (T(1) - r2)) * z.row(b);
    }
    return g;
  }
  std::string name() const override { return "hyperbolic-well:kappa=" + fields::format_param(kappa_); }

 private:
  static T rho_over_r(const T& r2) {
    using std::sqrt;
    if (r2 < T(1e-8)) return T(2) * (T(1) + r2 / T(3) + r2 * r2 / T(5));
    const T r = sqrt(r2);
    return T(2) * atanh_(r) / r;
  }
  double kappa_;
};

}  // namespace cwm::study
