// O: the exact Ornstein-Uhlenbeck update over a time tau with the conformal noise scale
// (REFERENCE.md 4 step 4): c = lambda(z), capped smoothly as cf_max tanh(c / cf_max) when
// cf_max > 0; p <- c1 p + c2 c xi with c1 = exp(-gamma tau), c2 = sqrt(max(0, (1 - c1^2) T_c)).
#pragma once
#include <cmath>

#include "integrators/noise.hpp"
#include "integrators/substeps/metric.hpp"

namespace cwm {

struct OUCoefficients {
  double c1 = 1, c2 = 0;
};

inline OUCoefficients ou_coefficients(double gamma, double tau, double T_c) {
  const double c1 = std::exp(-gamma * tau);
  return {c1, std::sqrt(std::max(0.0, (1.0 - c1 * c1) * T_c))};
}

template <class T>
void thermostat(Mat<T>& p, const Mat<T>& z, OUCoefficients c, double cf_max, Metric metric, NoiseSource<T>& noise) {
  Mat<T> xi(p.rows(), p.cols());
  noise.normal(xi);
  Vec<T> cf = conformal_factor(z, metric);
  if (cf_max > 0)
    for (Index b = 0; b < cf.size(); ++b) {
      using std::tanh;
      cf(b) = T(cf_max) * tanh(cf(b) / T(cf_max));
    }
  p = T(c.c1) * p + T(c.c2) * geom::scale_rows(cf, xi);
}

}  // namespace cwm
