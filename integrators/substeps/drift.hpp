// A: the position drift over a time tau.
//   seed       REFERENCE.md 4 step 3: v = lambda_inv_sq p, w = v - (tau/2) Gamma(z)[v, v], squashed by
//              V_alg when > 0, z <- project(exp_z(tau w)); p unchanged
//   exp        the exponential map of v without the Christoffel correction; p unchanged
//   euclidean  z <- z + tau lambda^-2 p (projected on the ball); p unchanged
// (Further variants register in the same switch.)
#pragma once
#include "integrators/substeps/metric.hpp"
#include "integrators/substeps/squash.hpp"

namespace cwm {

enum class DriftVariant { Seed, Exp, Geodesic, Euclidean };

template <class T>
void drift(Mat<T>& z, Mat<T>& p, double tau, DriftVariant variant, double V_alg, Metric metric);

namespace detail {
template <class T>
Mat<T> contravariant_velocity(const Mat<T>& z, const Mat<T>& p, Metric metric) {
  return geom::scale_rows(inverse_metric_factor(z, metric), p);
}
}  // namespace detail

template <class T>
void drift_seed(Mat<T>& z, const Mat<T>& p, double tau, double V_alg, Metric metric) {
  const Mat<T> v = detail::contravariant_velocity(z, p, metric);
  Mat<T> w = metric == Metric::Flat ? v : Mat<T>(v - T(tau / 2.0) * geom::christoffel(z, v));
  if (V_alg > 0) squash_rows(w, V_alg);
  if (metric == Metric::Flat) {
    z += T(tau) * w;
  } else {
    z = geom::project_to_ball(geom::exp_map(z, Mat<T>(T(tau) * w)));
  }
}

template <class T>
void drift_exp(Mat<T>& z, const Mat<T>& p, double tau, double V_alg, Metric metric) {
  Mat<T> w = detail::contravariant_velocity(z, p, metric);
  if (V_alg > 0) squash_rows(w, V_alg);
  if (metric == Metric::Flat) {
    z += T(tau) * w;
  } else {
    z = geom::project_to_ball(geom::exp_map(z, Mat<T>(T(tau) * w)));
  }
}

template <class T>
void drift_euclidean(Mat<T>& z, const Mat<T>& p, double tau, double V_alg, Metric metric) {
  Mat<T> w = detail::contravariant_velocity(z, p, metric);
  if (V_alg > 0) squash_rows(w, V_alg);
  z += T(tau) * w;
  if (metric == Metric::Poincare) z = geom::project_to_ball(z);
}

template <class T>
void drift(Mat<T>& z, Mat<T>& p, double tau, DriftVariant variant, double V_alg, Metric metric) {
  switch (variant) {
    case DriftVariant::Seed: return drift_seed(z, p, tau, V_alg, metric);
    case DriftVariant::Exp: return drift_exp(z, p, tau, V_alg, metric);
    case DriftVariant::Euclidean: return drift_euclidean(z, p, tau, V_alg, metric);
    case DriftVariant::Geodesic: break;
  }
  throw std::invalid_argument("drift variant 'geodesic' is not implemented yet");
}

}  // namespace cwm
