// Reverse mode of control_field (control.hpp): du [B, D] -> plan cotangents (V1), the
// effective lift weight's cotangent (V2 with lift weights), and V1's input cotangents into `in`.
#pragma once
#include "model/control.hpp"
#include "model/model_plans_backward.hpp"

namespace cwm {

template <class T>
void control_field_backward(const ModelConfig& c, const WorldModelPlans<T>& P, const Vec<T>& lz, const Mat<T>& a,
                            const Mat<T>& rw, const Mat<T>& feats, const HeadTape<T>& t, const Mat<T>& du,
                            WorldModelPlanGrads<T>& pg, nn::AttendInputGrad<T> in) {
  if (!c.v2())
    nn::attend_backward<T>(P.control, lz, &a, &rw, feats, t.att, t.G, du, pg.control, in);
  else if (has_lift_weights(c))  // u = a W^T: dW += du^T a
    pg.dlift_eff.noalias() += du.transpose() * a;
}

}  // namespace cwm
