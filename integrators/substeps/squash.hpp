// The CFL squashing map psi_X(y) = X y / (X + |y|) (design 5): direction-preserving, |psi| < X.
#pragma once
#include "geometry/poincare.hpp"

namespace cwm {

template <class T>
void squash_rows(Mat<T>& y, double X) {
  for (Index b = 0; b < y.rows(); ++b) {
    using std::sqrt;
    const T n = sqrt(T(y.row(b).squaredNorm()));
    y.row(b) = (T(X) / (T(X) + n)) * y.row(b);
  }
}

}  // namespace cwm
