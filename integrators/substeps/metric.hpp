// The metric the sub-steps integrate on. `Poincare` is the ball with the reference's epsilons
// (lambda_inv_sq = 1 / (lambda^2 + 1e-6)); `Flat` is R^D (lambda = 1, no curvature, no projection),
// for reproducing classic Euclidean results.
#pragma once
#include <string>

#include "geometry/poincare.hpp"

namespace cwm {

enum class Metric { Poincare, Flat };

// lambda^-2 per row (1 on the flat metric).
template <class T>
Vec<T> inverse_metric_factor(const Mat<T>& z, Metric m) {
  if (m == Metric::Flat) return Vec<T>::Ones(z.rows());
  return geom::lambda_inv_sq(z);
}

// lambda per row (1 on the flat metric).
template <class T>
Vec<T> conformal_factor(const Mat<T>& z, Metric m) {
  if (m == Metric::Flat) return Vec<T>::Ones(z.rows());
  return geom::conformal_factor(z);
}

}  // namespace cwm
