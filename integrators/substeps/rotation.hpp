// R: the curl rotation dp/dt = beta lambda^-2(z) F(z) p over a time tau, with
// T = (tau / 2) beta lambda^-2(z) F(z) (antisymmetric). The variants differ in how they
// approximate the exact flow exp(2T) p:
//   boris-reference  p' = p + T p,  p+ = p + 2 / (1 + sum T_ij^2) T p'   (REFERENCE.md 4; not norm-preserving)
//   boris            the classic factor 2 / (1 + 1/2 sum T_ij^2): exact norm for a single-plane T
//   cayley           (I - T)^-1 (I + T) p: orthogonal for every antisymmetric T
//   exp              exp(2T) p: the exact flow (for a field frozen over the sub-step)
//   naive            p + 2 T p: first order, grows |p|
#pragma once
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "integrators/substeps/metric.hpp"

namespace cwm {

enum class RotationVariant { BorisReference, Boris, Cayley, Exp, Naive };

// T for row b: (tau/2) beta lambda^-2 F_b as a D x D matrix.
template <class T>
Mat<T> rotation_generator(const Mat<T>& F, Index b, Index D, T scale) {
  Mat<T> Tm(D, D);
  for (Index i = 0; i < D; ++i)
    for (Index j = 0; j < D; ++j) Tm(i, j) = scale * F(b, i * D + j);
  return Tm;
}

// Rotates p in place. F is the curl [B, D*D] before the coupling beta.
template <class T>
void rotate(Mat<T>& p, const Mat<T>& z, const Mat<T>& F, double tau, double beta, RotationVariant variant,
            Metric metric) {
  const Index B = p.rows(), D = p.cols();
  const Vec<T> li2 = inverse_metric_factor(z, metric);
  for (Index b = 0; b < B; ++b) {
    const Mat<T> Tm = rotation_generator(F, b, D, T(tau / 2.0 * beta) * li2(b));
    const Vec<T> pb = p.row(b).transpose();
    Vec<T> out;
    switch (variant) {
      case RotationVariant::BorisReference:
      case RotationVariant::Boris: {
        const T t2 = Tm.squaredNorm();
        const T s = variant == RotationVariant::BorisReference ? T(2) / (T(1) + t2) : T(2) / (T(1) + T(0.5) * t2);
        const Vec<T> pp = pb + Tm * pb;
        out = pb + s * (Tm * pp);
        break;
      }
      case RotationVariant::Cayley: {
        const Mat<T> I = Mat<T>::Identity(D, D);
        out = (I - Tm).partialPivLu().solve(Vec<T>((I + Tm) * pb));
        break;
      }
      case RotationVariant::Exp: {
        if constexpr (std::is_floating_point_v<T>) {
          const Mat<T> twoT = T(2) * Tm;
          out = twoT.exp() * pb;
        } else {
          throw std::invalid_argument("rotation 'exp' is available for float and double only");
        }
        break;
      }
      case RotationVariant::Naive:
        out = pb + T(2) * (Tm * pb);
        break;
    }
    p.row(b) = out.transpose();
  }
}

}  // namespace cwm
