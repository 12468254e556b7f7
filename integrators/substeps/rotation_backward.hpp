// Reverse passes of the R sub-step (rotation.hpp) for the trainable variants boris-reference,
// cayley and exp: given the momentum pm before the rotation at z with curl F over tau, and the
// cotangent g of the rotated momentum, rotation_backward accumulates dpm, dz and dF += J^T g.
// Per particle the rotation is a map of the generator T = c F_b with c = (tau/2) beta lambda^-2(z_b)
// (rotation_generator); the chain from T into F and z (generator_backward) is the same for every
// variant, and each variant's reverse pass through its map is a kernel of one particle:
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
#include "geometry/poincare.hpp"
#include "geometry/poincare_backward.hpp"
#include "integrators/substeps/rotation.hpp"
#include "integrators/substeps/variant_names.hpp"

namespace cwm {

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

// T = c F_b with c = kc lambda^-2(z_b): dF_b += c dT; returns the cotangent of lambda^-2(z_b).
inline double generator_backward(const Mat<double>& F, Index b, Index D, double c, double kc, const Mat<double>& dT,
                                 Mat<double>& dF) {
  double dc = 0;
  for (Index i = 0; i < D; ++i)
    for (Index j = 0; j < D; ++j) {
      dF(b, i * D + j) += c * dT(i, j);
      dc += dT(i, j) * F(b, i * D + j);
    }
  return kc * dc;
}

// boris-reference for one particle: sets dp and dT (the operations, in their order, of the pass the
// golden gradients were matched with).
inline void boris_reference_row_backward(const Mat<double>& Tm, const Vec<double>& p, const Vec<double>& g,
                                         Vec<double>& dp, Mat<double>& dT) {
  const double t2 = Tm.squaredNorm();
  const double s = 2.0 / (1.0 + t2);
  const Vec<double> pp = p + Tm * p;
  // out = p + s T pp
  dp = g;
  const double ds = g.dot(Tm * pp);
  dT = s * g * pp.transpose();
  const Vec<double> dpp = s * Tm.transpose() * g;
  // pp = p + T p
  dp += dpp + Tm.transpose() * dpp;
  dT += dpp * p.transpose();
  // s = 2 / (1 + |T|^2)
  dT += (ds * -2.0 / ((1.0 + t2) * (1.0 + t2))) * 2.0 * Tm;
}

namespace detail {
// The per-particle loop every variant shares: T = c F_b, the variant's kernel `row(T, p, g, dp, dT)`
// (which sets dp and dT), then the chain from T into F and, through lambda^-2, into z.
template <class RowBackward>
void rotation_rows_backward(const Mat<double>& z, const Mat<double>& F, const Mat<double>& pm, double tau, double beta,
                            const Mat<double>& g, Mat<double>& dpm, Mat<double>& dz, Mat<double>& dF, RowBackward row) {
  const Index B = pm.rows(), D = pm.cols();
  const Vec<double> li2 = geom::lambda_inv_sq(z);
  const double kc = tau / 2.0 * beta;
  Vec<double> dli2(B);
  Mat<double> dT(D, D);
  Vec<double> dpb(D);
  for (Index b = 0; b < B; ++b) {
    const double c = kc * li2(b);
    const Mat<double> Tm = rotation_generator(F, b, D, c);
    const Vec<double> pb = pm.row(b).transpose();
    const Vec<double> gb = g.row(b).transpose();
    row(Tm, pb, gb, dpb, dT);
    dli2(b) = generator_backward(F, b, D, c, kc, dT, dF);
    dpm.row(b) += dpb.transpose();
  }
  geom::lambda_inv_sq_vjp(z, dli2, dz);
}

// A kernel that accumulates into dp and dT (cayley, exp) as one that sets them.
template <class Accumulating>
auto zeroed(Accumulating kernel) {
  return [kernel](const Mat<double>& Tm, const Vec<double>& p, const Vec<double>& g, Vec<double>& dp, Mat<double>& dT) {
    dT.setZero(), dp.setZero();
    kernel(Tm, p, g, dp, dT);
  };
}
}  // namespace detail

// The boris-reference rotation (the reference's): dpm, dz, dF += J^T g.
inline void boris_backward(const Mat<double>& z, const Mat<double>& F, const Mat<double>& pm, double tau, double beta,
                           const Mat<double>& g, Mat<double>& dpm, Mat<double>& dz, Mat<double>& dF) {
  detail::rotation_rows_backward(z, F, pm, tau, beta, g, dpm, dz, dF, boris_reference_row_backward);
}

// The rotation of pm at z with curl F over tau by `variant`: dpm, dz, dF += J^T g (InputError for a
// variant without a reverse pass).
inline void rotation_backward(const Mat<double>& z, const Mat<double>& F, const Mat<double>& pm, double tau, double beta,
                              RotationVariant variant, const Mat<double>& g, Mat<double>& dpm, Mat<double>& dz,
                              Mat<double>& dF) {
  switch (variant) {
    case RotationVariant::BorisReference: return boris_backward(z, F, pm, tau, beta, g, dpm, dz, dF);
    case RotationVariant::Cayley:
      return detail::rotation_rows_backward(z, F, pm, tau, beta, g, dpm, dz, dF, detail::zeroed(cayley_row_backward<double>));
    case RotationVariant::Exp:
      return detail::rotation_rows_backward(z, F, pm, tau, beta, g, dpm, dz, dF, detail::zeroed(exp_row_backward<double>));
    default:
      throw InputError("rotation_backward: no reverse pass for the rotation '" + to_string(variant) + "'");
  }
}

}  // namespace cwm
