// The control u [B, D] the kicks subtract (REFERENCE.md 3; REFERENCE-v2.md 3): V1's
// CovariantControlField u(z, a, rw), an attention head with action and chart context; V2's
// control_lift(a) (a [B, C]; the identity when C = D), which ignores z and rw. Written once for
// every scalar (reverse pass: control_backward.hpp).
#pragma once
#include "model/model_plans.hpp"

namespace cwm {

template <class T>
Mat<T> control_lift(const ModelConfig& c, const WorldModelPlans<T>& P, const Mat<T>& a) {
  if (!has_lift_weights(c)) return a;
  return a * P.lift_W.transpose();
}

// `feats`: query_features(z) or null; `tape` is used by V1 only (V2's reverse pass needs only a).
template <class T>
Mat<T> control_field(const ModelConfig& c, const WorldModelPlans<T>& P, const Mat<T>& z, const Mat<T>& a, const Mat<T>& rw,
                     const Mat<T>* feats = nullptr, HeadTape<T>* tape = nullptr) {
  if (c.v2()) return control_lift(c, P, a);
  return head_forward<T>(P.control, z, &a, &rw, feats, tape);
}

}  // namespace cwm
