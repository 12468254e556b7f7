// Reverse passes of the trainable rotation maps of rotation.hpp (boris-reference, cayley, exp)
// for one particle: given the generator T (D x D, rotation_generator's (tau/2) beta lambda^-2 F),
// the momentum p before the rotation and the cotangent g of p+, they accumulate
// dp += (dp+/dp)^T g and dT += (dp+/dT)^T g. The chain from T into F and z (through lambda) is
// the caller's, because it is the same for every variant (grad::rotation_backward).
//
//   boris-reference  p' = p + T p, p+ = p + s T p' with s = 2 / (1 + sum T_ij^2): the product rule
//           through p', T and s (the operations, in their order, of the pass the golden gradients
//           were matched with, so the reference's training is unchanged bit for bit).
//   cayley  p+ = (I - T)^-1 (I + T) p = 2 q - p with (I - T) q = p (as the forward, by LU):
//           with u = (I - T)^-T (2 g):  dp += u - g,  dT += u q^T
//           (d p+ = 2 (I - T)^-1 dT q, so <g, d p+> = <u q^T, dT>).
//   exp     p+ = exp(X) p with X = 2T: dp += exp(X)^T g and dX = L(X^T, g p^T), where L(A, E)
//           is the Frechet derivative of the matrix exponential, whose adjoint is L(A^T, .)
//           (<G, L(A, E)> = <L(A^T, G), E>). L(A, E) is the upper-right block of
//           exp([[A, E], [0, A]]) and exp(A) its diagonal blocks, so one 2D x 2D exponential gives
//           both dp and dT = 2 dX. E = g p^T is scaled to unit norm first (L is linear in E) so that
//           the scaling-and-squaring step count is set by X, not by the size of the cotangent.
#pragma once
#include <type_traits>
#include <unsupported/Eigen/MatrixFunctions>

#include "core/types.hpp"

namespace cwm {

template <class T>
void boris_reference_row_backward(const Mat<T>& Tm, const Vec<T>& p, const Vec<T>& g, Vec<T>& dp, Mat<T>& dT) {
  const T t2 = Tm.squaredNorm();
  const T s = T(2) / (T(1) + t2);
  const Vec<T> pp = p + Tm * p;
  // out = p + s T pp
  dp += g;
  const T ds = g.dot(Tm * pp);
  dT += s * g * pp.transpose();
  const Vec<T> dpp = s * Tm.transpose() * g;
  // pp = p + T p
  dp += dpp + Tm.transpose() * dpp;
  dT += dpp * p.transpose();
  // s = 2 / (1 + |T|^2)
  dT += (ds * T(-2) / ((T(1) + t2) * (T(1) + t2))) * T(2) * Tm;
}

template <class T>
void cayley_row_backward(const Mat<T>& Tm, const Vec<T>& p, const Vec<T>& g, Vec<T>& dp, Mat<T>& dT) {
  Mat<T> A = -Tm;
  A.diagonal().array() += T(1);
  const Eigen::PartialPivLU<Mat<T>> lu(A);
  const Vec<T> q = lu.solve(p);
  const Vec<T> u = lu.transpose().solve(Vec<T>(T(2) * g));
  dp += u - g;
  dT += u * q.transpose();
}

template <class T>
void exp_row_backward(const Mat<T>& Tm, const Vec<T>& p, const Vec<T>& g, Vec<T>& dp, Mat<T>& dT) {
  static_assert(std::is_floating_point_v<T>, "the exp rotation is available for float and double only");
  const Index D = Tm.rows();
  const Mat<T> E = g * p.transpose();
  const T e = E.norm();
  Mat<T> blocks = Mat<T>::Zero(2 * D, 2 * D);
  const Mat<T> Xt = T(2) * Tm.transpose();
  blocks.topLeftCorner(D, D) = Xt;
  blocks.bottomRightCorner(D, D) = Xt;
  if (e > T(0)) blocks.topRightCorner(D, D) = E / e;
  const Mat<T> ex = blocks.exp();
  dp += ex.topLeftCorner(D, D) * g;  // exp(X^T) g = exp(X)^T g
  if (e > T(0)) dT += (T(2) * e) * ex.topRightCorner(D, D);
}

}  // namespace cwm
