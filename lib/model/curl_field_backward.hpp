// Reverse mode of curl_field (curl_field.hpp): dF [B, D*D] -> the head's output cotangent
// dF_ij - dF_ji on the upper triangle, then the head's plan and input cotangents (`in`).
#pragma once
#include "model/curl_field.hpp"
#include "model/model_plans_backward.hpp"

namespace cwm {

template <class T>
void curl_field_backward(const WorldModelPlans<T>& P, const Vec<T>& lz, const Mat<T>& a, const Mat<T>& feats,
                         const HeadTape<T>& t, const Mat<T>& dF, WorldModelPlanGrads<T>& pg, nn::AttendInputGrad<T> in) {
  const Index B = feats.rows(), D = P.curl.D;
  Mat<T> dup(B, t.att.out.cols());
  Index k = 0;
  for (Index i = 0; i < D; ++i)
    for (Index j = i + 1; j < D; ++j, ++k) dup.col(k) = dF.col(i * D + j) - dF.col(j * D + i);
  nn::attend_backward<T>(P.curl, lz, &a, nullptr, feats, t.att, t.G, dup, pg.curl, in);
}

}  // namespace cwm
