// O: the exact Ornstein-Uhlenbeck update over a time tau with the conformal noise scale
// (REFERENCE.md 4 step 4): c = lambda(z), capped smoothly as cf_max tanh(c / cf_max) when
// cf_max > 0; p <- c1 p + c2 c xi with c1 = exp(-gamma tau), c2 = sqrt(max(0, (1 - c1^2) T_c)).
//
// This is the exact solution of dp = -gamma p dt + sqrt(2 gamma T_c) lambda dW at frozen z, whose
// stationary law N(0, T_c lambda^2 I) is the momentum marginal of exp(-(1/2 lambda^-2 |p|^2) / T_c).
// When c2 = 0 (T_c = 0, or the supervised integration) no draw is taken: the draws would be
// multiplied by zero, and skipping them saves the dominant cost of a deterministic step.
#pragma once
#include <cmath>

#include "random/noise.hpp"
#include "integrators/substeps/metric.hpp"

namespace cwm {

struct OUCoefficients {
  double c1 = 1, c2 = 0;
};

inline OUCoefficients ou_coefficients(double gamma, double tau, double T_c) {
  const double c1 = std::exp(-gamma * tau);
  return {c1, std::sqrt(std::max(0.0, (1.0 - c1 * c1) * T_c))};
}

// `xi` is scratch for the draws (resized to p's shape). `scale` (per row, optional): the
// risk-adaptive metric's s, so c = lambda(z) s before the cap (REFERENCE.md 8).
template <class T>
void thermostat(Mat<T>& p, const Mat<T>& z, OUCoefficients c, double cf_max, Geometry g, NoiseSource<T>& noise,
                Mat<T>& xi, const Vec<T>* scale = nullptr) {
  if (c.c2 == 0.0) {
    if (c.c1 != 1.0) p *= T(c.c1);
    return;
  }
  xi.resize(p.rows(), p.cols());
  noise.normal(xi);
  for (Index b = 0; b < p.rows(); ++b) {
    T cf = conformal_at(T(z.row(b).squaredNorm()), g);
    if (scale) cf *= (*scale)(b);
    if (cf_max > 0) {
      using std::tanh;
      cf = T(cf_max) * tanh(cf / T(cf_max));
    }
    p.row(b) = T(c.c1) * p.row(b) + T(c.c2) * (xi.row(b) * cf);
  }
}

template <class T>
void thermostat(Mat<T>& p, const Mat<T>& z, OUCoefficients c, double cf_max, Geometry g, NoiseSource<T>& noise) {
  Mat<T> xi;
  thermostat(p, z, c, cf_max, g, noise, xi);
}

}  // namespace cwm
