// Reverse mode of chart_logits (chart_target.hpp): dlogits [B, K] -> plan and input cotangents.
#pragma once
#include "model/chart_target.hpp"
#include "model/model_plans_backward.hpp"

namespace cwm {

template <class T>
void chart_logits_backward(const WorldModelPlans<T>& P, const Vec<T>& lz, const Mat<T>& a, const Mat<T>& rw,
                           const Mat<T>& feats, const HeadTape<T>& t, const Mat<T>& dlogits, WorldModelPlanGrads<T>& pg,
                           nn::AttendInputGrad<T> in) {
  nn::attend_backward<T>(P.chart, lz, &a, &rw, feats, t.att, t.G, dlogits, pg.chart, in);
}

}  // namespace cwm
