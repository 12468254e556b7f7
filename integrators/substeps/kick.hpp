// B: the momentum kick p <- p - tau * kick, kick = force - control, with or without the CFL force
// squashing psi_Fmax (REFERENCE.md 4, step 1).
//   squashed  kick = psi_Fmax(force - control) when F_max > 0 (the reference; F_max = 0 disables it)
//   plain     kick = force - control, whatever F_max is
#pragma once
#include "integrators/fields/field.hpp"
#include "integrators/substeps/squash.hpp"

namespace cwm {

enum class KickVariant { Squashed, Plain };

// The net kick force - control of a field evaluation, squashed when F_max > 0.
template <class T>
Mat<T> net_kick(const FieldValues<T>& f, double F_max) {
  Mat<T> k = f.force - f.control;
  if (F_max > 0) squash_rows(k, F_max);
  return k;
}

template <class T>
Mat<T> net_kick(const FieldValues<T>& f, double F_max, KickVariant v) {
  return net_kick(f, v == KickVariant::Squashed ? F_max : 0.0);
}

template <class T>
void kick(Mat<T>& p, const Mat<T>& net, double tau) {
  p.noalias() -= T(tau) * net;
}

}  // namespace cwm
