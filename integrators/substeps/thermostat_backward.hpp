// Reverse mode of the thermostat (thermostat.hpp, REFERENCE.md 4 step 4) at its recorded draw:
// p2 = c1 p1 + c2 c(z) xi with c = lambda(z) (times the risk metric's s), capped smoothly as
// cf_max tanh(c / cf_max) when cf_max > 0.
#pragma once
#include <cmath>

#include "geometry/poincare.hpp"
#include "geometry/poincare_backward.hpp"
#include "integrators/substeps/thermostat.hpp"

namespace cwm {

// g: the cotangent of p2; dp1, dz (and, with `scale`, dscale) += J^T g.
inline void thermostat_backward(const Mat<double>& z, const Mat<double>& xi, OUCoefficients ou, double cf_max,
                                const Mat<double>& g, Mat<double>& dp1, Mat<double>& dz,
                                const Vec<double>* scale = nullptr, Vec<double>* dscale = nullptr) {
  dp1 += ou.c1 * g;
  if (ou.c2 == 0) return;
  const Vec<double> cf = geom::conformal_factor(z);
  Vec<double> dl(z.rows());
  for (Index b = 0; b < z.rows(); ++b) {
    const double s = scale ? (*scale)(b) : 1.0;
    double d = ou.c2 * xi.row(b).dot(g.row(b));
    if (cf_max > 0) {
      const double t = std::tanh(cf(b) * s / cf_max);
      d *= 1.0 - t * t;
    }
    dl(b) = d * s;  // c = lambda s
    if (scale) (*dscale)(b) += d * cf(b);
  }
  geom::conformal_factor_vjp(z, dl, dz);
}

}  // namespace cwm
