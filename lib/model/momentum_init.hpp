// CovariantMomentumInit (REFERENCE.md 3): p = lambda(z)^2 net(z), net(z) = z W^T with W the
// effective (spectral-normalised) weight. Written once for every scalar (reverse pass:
// momentum_init_backward.hpp).
#pragma once
#include "geometry/poincare.hpp"
#include "model/model_plans.hpp"

namespace cwm {

template <class T>
Mat<T> momentum_init(const WorldModelPlans<T>& P, const Mat<T>& z) {
  const Vec<T> l = geom::conformal_factor(z);
  return geom::scale_rows(Vec<T>(l.array() * l.array()), Mat<T>(z * P.momentum_W.transpose()));
}

}  // namespace cwm
