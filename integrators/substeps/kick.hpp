// B: the momentum kick p <- p - tau * kick, kick = force - control, optionally squashed by the
// CFL force bound F_max (REFERENCE.md 4, step 1).
#pragma once
#include "integrators/fields/field.hpp"
#include "integrators/substeps/squash.hpp"

namespace cwm {

// The net kick force - control of a field evaluation, squashed when F_max > 0.
template <class T>
Mat<T> net_kick(const FieldValues<T>& f, double F_max) {
  Mat<T> k = f.force - f.control;
  if (F_max > 0) squash_rows(k, F_max);
  return k;
}

template <class T>
void kick(Mat<T>& p, const Mat<T>& net, double tau) {
  p.noalias() -= T(tau) * net;
}

}  // namespace cwm
