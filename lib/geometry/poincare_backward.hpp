// Reverse-mode derivatives (vector-Jacobian products) of the Poincare-ball functions of
// poincare.hpp. Each *_vjp takes the forward inputs and the output cotangent g and returns (or
// accumulates) the input cotangents. Every clamp takes the same branch as the forward and passes
// no gradient on its clamped side, exactly as autograd does (torch.clamp passes the gradient at
// equality, as does clamp_min / clamp_max here). The norm of a zero vector passes no gradient.
#pragma once
#include "geometry/poincare.hpp"

namespace cwm::geom {

// d|x| / dx applied to dn: dn x / |x| (0 at x = 0).
template <class T>
void norm_vjp_row(const Mat<T>& x, Index b, const T& n, const T& dn, Mat<T>& dx) {
  if (n > T(0)) dx.row(b) += (dn / n) * x.row(b);
}

// mobius_add(x, y): accumulates into dx / dy (either may be null).
template <class T>
void mobius_add_vjp(const Mat<T>& x, const Mat<T>& y, const Mat<T>& g, Mat<T>* dx, Mat<T>* dy) {
  for (Index b = 0; b < x.rows(); ++b) {
    const T xy = x.row(b).dot(y.row(b)), x2 = x.row(b).squaredNorm(), y2 = y.row(b).squaredNorm();
    const T a = T(1) + T(2) * xy + y2;
    const T c = T(1) - x2;
    const T den = T(1) + T(2) * xy + x2 * y2 + T(kMobiusEps);
    // out = num / den
    const T g_num = g.row(b).dot(a * x.row(b) + c * y.row(b));
    const T dden = -g_num / (den * den);
    const T da = g.row(b).dot(x.row(b)) / den, dc = g.row(b).dot(y.row(b)) / den;
    const T dxy = T(2) * da + T(2) * dden;
    const T dx2 = -dc + y2 * dden;
    const T dy2 = da + x2 * dden;
    if (dx) dx->row(b) += (a / den) * g.row(b) + dxy * y.row(b) + T(2) * dx2 * x.row(b);
    if (dy) dy->row(b) += (c / den) * g.row(b) + dxy * x.row(b) + T(2) * dy2 * y.row(b);
  }
}

// distance(x, y) with cotangent dd [B]: accumulates into dx / dy (either may be null).
template <class T>
void distance_vjp(const Mat<T>& x, const Mat<T>& y, const Vec<T>& dd, Mat<T>* dx, Mat<T>* dy) {
  const Mat<T> mx = -x;
  const Mat<T> m = mobius_add(mx, y);
  Mat<T> dm = Mat<T>::Zero(m.rows(), m.cols());
  for (Index b = 0; b < m.rows(); ++b) {
    using std::sqrt;
    const T n = sqrt(m.row(b).squaredNorm());
    if (n < T(kAtanhClamp) || n > T(1.0 - kAtanhClamp)) continue;  // clamped: no gradient
    const T dn = dd(b) * T(2) / (T(1) - n * n);                   // d(2 atanh n)/dn
    norm_vjp_row(m, b, n, dn, dm);
  }
  Mat<T> dmx = Mat<T>::Zero(x.rows(), x.cols());
  mobius_add_vjp(mx, y, dm, &dmx, dy);
  if (dx) *dx -= dmx;
}

// conformal_factor(z) with cotangent dl [B]: dz += dl dlambda/dz.
template <class T>
void conformal_factor_vjp(const Mat<T>& z, const Vec<T>& dl, Mat<T>& dz) {
  for (Index b = 0; b < z.rows(); ++b) {
    const T r2 = z.row(b).squaredNorm();
    if (r2 > T(1.0 - kConformalEps)) continue;  // min(|z|^2, 1 - 1e-6) clamped
    const T den = T(1) - r2 + T(kConformalEps);
    // lambda = 2 / den, dlambda/dr2 = 2 / den^2, dr2/dz = 2 z
    dz.row(b) += (dl(b) * T(4) / (den * den)) * z.row(b);
  }
}

// lambda_inv_sq(z) = 1 / (lambda^2 + 1e-6) with cotangent dli [B].
template <class T>
void lambda_inv_sq_vjp(const Mat<T>& z, const Vec<T>& dli, Mat<T>& dz) {
  const Vec<T> l = conformal_factor(z);
  Vec<T> dl(z.rows());
  for (Index b = 0; b < z.rows(); ++b) {
    const T q = T(1) / (l(b) * l(b) + T(kLambdaInvSqEps));
    dl(b) = -dli(b) * T(2) * l(b) * q * q;
  }
  conformal_factor_vjp(z, dl, dz);
}

// g_inv(z) = (max(1 - |z|^2, 1e-6) / 2)^2 with cotangent dg [B].
template <class T>
void g_inv_vjp(const Mat<T>& z, const Vec<T>& dg, Mat<T>& dz) {
  for (Index b = 0; b < z.rows(); ++b) {
    const T om = T(1) - z.row(b).squaredNorm();
    if (om < T(1e-6)) continue;
    const T o = om / T(2);
    // dg/dr2 = 2 o * (-1/2) = -o; dr2/dz = 2 z
    dz.row(b) += (dg(b) * T(-2) * o) * z.row(b);
  }
}

// exp_map(z, v): accumulates into dz / dv (either may be null).
template <class T>
void exp_map_vjp(const Mat<T>& z, const Mat<T>& v, const Mat<T>& g, Mat<T>* dz, Mat<T>* dv) {
  const Index B = v.rows();
  Mat<T> w(B, v.cols());
  Vec<T> lz(B), n(B), vn(B), th(B);
  for (Index b = 0; b < B; ++b) {
    using std::sqrt;
    using std::tanh;
    lz(b) = T(2) / clamp_min(T(1) - z.row(b).squaredNorm(), kOneMinusR2Min);
    vn(b) = sqrt(v.row(b).squaredNorm());
    n(b) = clamp_min(vn(b), kOneMinusR2Min);
    th(b) = tanh(lz(b) * n(b) / T(2));
    w.row(b) = (th(b) / n(b)) * v.row(b);
  }
  Mat<T> dw = Mat<T>::Zero(B, v.cols());
  mobius_add_vjp(z, w, g, dz, &dw);
  for (Index b = 0; b < B; ++b) {
    const T f = th(b) / n(b);
    const T df = dw.row(b).dot(v.row(b));
    if (dv) dv->row(b) += f * dw.row(b);
    const T dth = df / n(b);
    T dn = -df * th(b) / (n(b) * n(b));
    const T du = dth * (T(1) - th(b) * th(b));
    const T dlz = du * n(b) / T(2);
    dn += du * lz(b) / T(2);
    if (dv && vn(b) >= T(kOneMinusR2Min)) norm_vjp_row(v, b, vn(b), dn, *dv);
    const T om = T(1) - z.row(b).squaredNorm();
    // lz = 2 / om, dlz/dr2 = 2 / om^2 = lz^2 / 2, dr2/dz = 2 z
    if (dz && om >= T(kOneMinusR2Min)) dz->row(b) += (dlz * T(4) / (om * om)) * z.row(b);
  }
}

// christoffel(z, v): accumulates into dz / dv (either may be null).
template <class T>
void christoffel_vjp(const Mat<T>& z, const Mat<T>& v, const Mat<T>& g, Mat<T>* dz, Mat<T>* dv) {
  for (Index b = 0; b < z.rows(); ++b) {
    const T zv = z.row(b).dot(v.row(b)), v2 = v.row(b).squaredNorm();
    const T om = T(1) - z.row(b).squaredNorm();
    const T den = clamp_min(om, kOneMinusR2Min);
    const auto num = (T(4) * zv * v.row(b) - T(2) * v2 * z.row(b)).eval();
    const T dden = -g.row(b).dot(num) / (den * den);
    const T dzv = T(4) * g.row(b).dot(v.row(b)) / den;
    const T dv2 = T(-2) * g.row(b).dot(z.row(b)) / den;
    if (dv) dv->row(b) += (T(4) * zv / den) * g.row(b) + dzv * z.row(b) + T(2) * dv2 * v.row(b);
    if (dz) {
      dz->row(b) += (T(-2) * v2 / den) * g.row(b) + dzv * v.row(b);
      if (om >= T(kOneMinusR2Min)) dz->row(b) += (T(-2) * dden) * z.row(b);  // den = 1 - |z|^2
    }
  }
}

// project_to_ball(z): dz += J^T g.
template <class T>
void project_to_ball_vjp(const Mat<T>& z, const Mat<T>& g, Mat<T>& dz) {
  for (Index b = 0; b < z.rows(); ++b) {
    using std::sqrt;
    const T n = sqrt(z.row(b).squaredNorm());
    const T nm = clamp_min(n, kProjectNormMin);
    const T ratio = T(kProjectRadius) / nm;
    if (ratio > T(1)) {  // min(ratio, 1) = 1: the identity
      dz.row(b) += g.row(b);
      continue;
    }
    dz.row(b) += ratio * g.row(b);
    const T dnm = -g.row(b).dot(z.row(b)) * ratio / nm;
    if (n >= T(kProjectNormMin)) norm_vjp_row(z, b, n, dnm, dz);
  }
}

// The CFL squashing psi_X(y) = X y / (X + |y|) row by row: dy += J^T g.
template <class T>
void squash_rows_vjp(const Mat<T>& y, double X, const Mat<T>& g, Mat<T>& dy) {
  for (Index b = 0; b < y.rows(); ++b) {
    using std::sqrt;
    const T n = sqrt(y.row(b).squaredNorm());
    const T s = T(X) / (T(X) + n);
    dy.row(b) += s * g.row(b);
    const T dn = -g.row(b).dot(y.row(b)) * T(X) / ((T(X) + n) * (T(X) + n));
    norm_vjp_row(y, b, n, dn, dy);
  }
}

}  // namespace cwm::geom
