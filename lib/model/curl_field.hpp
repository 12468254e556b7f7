// CovariantValueCurl F(z, a) [B, D*D] (REFERENCE.md 3): an attention head with action context
// whose D(D-1)/2 outputs are the upper triangle of an antisymmetric matrix, row-major per sample;
// zero without Boris. Written once for every scalar (reverse pass: curl_field_backward.hpp).
#pragma once
#include "model/model_plans.hpp"

namespace cwm {

// `feats`: query_features(z) or null.
template <class T>
Mat<T> curl_field(const ModelConfig& c, const WorldModelPlans<T>& P, const Mat<T>& z, const Mat<T>& a,
                  const Mat<T>* feats = nullptr, HeadTape<T>* tape = nullptr) {
  const Index B = z.rows(), D = z.cols();
  Mat<T> F = Mat<T>::Zero(B, D * D);
  if (!c.use_boris) return F;
  const Mat<T> up = head_forward<T>(P.curl, z, &a, nullptr, feats, tape);
  Index k = 0;
  for (Index i = 0; i < D; ++i)
    for (Index j = i + 1; j < D; ++j, ++k)
      for (Index b = 0; b < B; ++b) {
        F(b, i * D + j) = up(b, k);
        F(b, j * D + i) = -up(b, k);
      }
  return F;
}

}  // namespace cwm
