// Stability scan (stability_scan.hpp).
#include "common/stability_scan.hpp"

#include <cmath>
#include <limits>

#include "common/energy_envelope.hpp"
#include "geometry/poincare.hpp"
#include "integrators/fields/analytic.hpp"
#include "integrators/schemes/integrate.hpp"
#include "random/noise.hpp"

namespace cwm::study {

namespace {
// Thrown by the step observer to stop a run that has left the stable set.
struct Unstable {};
}  // namespace

bool stable_at(const Scheme& scheme, const SchemeVariants& variants, const Field<double>& field, double beta,
               const Start& s, double h, double t_horizon) {
  StepParams par;
  par.h = h, par.gamma = 0.0, par.T_c = 0.0, par.beta_curl = beta;
  apply_variants(par, variants);
  Stepper<double> stepper(scheme, par);
  ZeroNoise<double> noise;
  Mat<double> z = s.z0, p = s.p0;
  const Index B = z.rows();
  const Mat<double> phi0 = stepper.values(z, field).phi;
  Vec<double> H0(B);
  for (Index b = 0; b < B; ++b) H0(b) = phi0(b, 0) + 0.5 * g_inv(z.row(b).squaredNorm()) * p.row(b).squaredNorm();
  const long n = std::max(1L, std::lround(std::ceil(t_horizon / h)));
  try {
    integrate(stepper, z, p, field, noise, n, [&](const StepState<double>& st) {
      if (!z.allFinite() || !p.allFinite()) throw Unstable{};
      const Mat<double>& phi = st.phi();
      for (Index b = 0; b < B; ++b) {
        const double r2 = z.row(b).squaredNorm();
        if (!(std::sqrt(r2) < geom::kProjectRadius * (1 - 1e-9))) throw Unstable{};
        const double H = phi(b, 0) + 0.5 * g_inv(r2) * p.row(b).squaredNorm();
        if (!(std::abs(H - H0(b)) <= std::max(1.0, std::abs(H0(b))))) throw Unstable{};
      }
    });
  } catch (const Unstable&) {
    return false;
  }
  return true;
}

StabilityScan scan_stability(const Scheme& scheme, const SchemeVariants& variants, const Field<double>& field,
                             double beta, const Start& s, double h_min, double h_max, int bisections,
                             double t_horizon) {
  StabilityScan r;
  r.method = "doubling from h = " + fields::format_param(h_min) + " to " + fields::format_param(h_max) + ", then " +
             std::to_string(bisections) + " geometric bisections; stable = finite, below the projection radius and " +
             "|H - H0| <= max(1, |H0|) for " + fields::format_param(t_horizon) + " time units at gamma = 0, T = 0";
  auto test = [&](double h) {
    const bool ok = stable_at(scheme, variants, field, beta, s, h, t_horizon);
    r.tried.push_back(h), r.stable.push_back(ok);
    return ok;
  };
  double lo = std::numeric_limits<double>::quiet_NaN(), hi = std::numeric_limits<double>::infinity();
  for (double h = h_min; h <= h_max * (1 + 1e-12); h *= 2) {
    if (!test(h)) {
      hi = h;
      break;
    }
    lo = h;
  }
  if (std::isfinite(hi) && !std::isnan(lo))
    for (int i = 0; i < bisections; ++i) {
      const double mid = std::sqrt(lo * hi);
      (test(mid) ? lo : hi) = mid;
    }
  r.largest_stable = lo, r.first_unstable = hi;
  return r;
}

}  // namespace cwm::study
