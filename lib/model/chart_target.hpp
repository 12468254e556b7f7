// CovariantChartTarget (REFERENCE.md 3): the chart predictor's logits [B, K], an attention head
// with action and chart context. Written once for every scalar (reverse pass:
// chart_target_backward.hpp).
#pragma once
#include "model/model_plans.hpp"

namespace cwm {

// `feats`: query_features(z) or null.
template <class T>
Mat<T> chart_logits(const WorldModelPlans<T>& P, const Mat<T>& z, const Mat<T>& a, const Mat<T>& rw,
                    const Mat<T>* feats = nullptr, HeadTape<T>* tape = nullptr) {
  return head_forward<T>(P.chart, z, &a, &rw, feats, tape);
}

}  // namespace cwm
