// Poincare-ball geometry (curvature -1), exactly as the reference computes it (REFERENCE.md 1),
// every clamp and epsilon included. All functions act on a batch: one point a row.
#pragma once
#include "core/scalar.hpp"
#include "core/types.hpp"

#include <vector>

namespace cwm::geom {

// Epsilons of the reference implementation, named once.
inline constexpr double kMobiusEps = 1e-5;     // added to the Mobius denominator
inline constexpr double kAtanhClamp = 1e-5;    // |.| clamped to [1e-5, 1 - 1e-5] before atanh
inline constexpr double kConformalEps = 1e-6;  // conformal factor: min(|z|^2, 1-1e-6) and +1e-6
inline constexpr double kLambdaInvSqEps = 1e-6;
inline constexpr double kOneMinusR2Min = 1e-5;  // max(1 - |z|^2, 1e-5) in exp/log/christoffel
inline constexpr double kProjectRadius = 0.99;
inline constexpr double kProjectNormMin = 1e-6;
inline constexpr double kNormalizeMin = 1e-12;

template <class T>
Vec<T> sq_norms(const Mat<T>& x) {
  return x.rowwise().squaredNorm();
}
template <class T>
Vec<T> norms(const Mat<T>& x) {
  return x.rowwise().squaredNorm().unaryExpr([](const T& s) {
    using std::sqrt;
    return sqrt(s);
  });
}
template <class T>
Vec<T> dots(const Mat<T>& x, const Mat<T>& y) {
  return (x.array() * y.array()).rowwise().sum();
}
// Multiplies row i of x by s(i).
template <class T>
Mat<T> scale_rows(const Vec<T>& s, const Mat<T>& x) {
  return (x.array().colwise() * s.array()).matrix();
}

// ((1 + 2<x,y> + |y|^2) x + (1 - |x|^2) y) / (1 + 2<x,y> + |x|^2 |y|^2 + 1e-5)
template <class T>
Mat<T> mobius_add(const Mat<T>& x, const Mat<T>& y) {
  const Vec<T> xy = dots(x, y), x2 = sq_norms(x), y2 = sq_norms(y);
  Mat<T> out(x.rows(), x.cols());
  for (Index b = 0; b < x.rows(); ++b) {
    const T a = T(1) + T(2) * xy(b) + y2(b);
    const T c = T(1) - x2(b);
    const T den = T(1) + T(2) * xy(b) + x2(b) * y2(b) + T(kMobiusEps);
    out.row(b) = (a * x.row(b) + c * y.row(b)) / den;
  }
  return out;
}

// 2 atanh(clamp(|(-x) (+) y|, 1e-5, 1 - 1e-5)), one value a row.
template <class T>
Vec<T> distance(const Mat<T>& x, const Mat<T>& y) {
  const Vec<T> n = norms(Mat<T>(mobius_add(Mat<T>(-x), y)));
  return n.unaryExpr([](const T& m) { return T(2) * atanh_(clamp(m, kAtanhClamp, 1.0 - kAtanhClamp)); });
}

// lambda(z) = 2 / (1 - min(|z|^2, 1 - 1e-6) + 1e-6)
template <class T>
Vec<T> conformal_factor(const Mat<T>& z) {
  return sq_norms(z).unaryExpr([](const T& r2) {
    return T(2) / (T(1) - clamp_max(r2, 1.0 - kConformalEps) + T(kConformalEps));
  });
}

// 1 / (lambda^2 + 1e-6)
template <class T>
Vec<T> lambda_inv_sq(const Mat<T>& z) {
  return conformal_factor(z).unaryExpr([](const T& l) { return T(1) / (l * l + T(kLambdaInvSqEps)); });
}

// The inverse-metric factor of the energy: g_inv(z) = (max(1 - |z|^2, 1e-6) / 2)^2.
template <class T>
Vec<T> g_inv(const Mat<T>& z) {
  return sq_norms(z).unaryExpr([](const T& r2) {
    const T o = clamp_min(T(1) - r2, 1e-6) / T(2);
    return o * o;
  });
}

template <class T>
Mat<T> exp_map(const Mat<T>& z, const Mat<T>& v) {
  const Vec<T> z2 = sq_norms(z), vn = norms(v);
  Mat<T> w(v.rows(), v.cols());
  for (Index b = 0; b < v.rows(); ++b) {
    using std::tanh;
    const T lz = T(2) / clamp_min(T(1) - z2(b), kOneMinusR2Min);
    const T n = clamp_min(vn(b), kOneMinusR2Min);
    w.row(b) = (tanh(lz * n / T(2)) / n) * v.row(b);
  }
  return mobius_add(z, w);
}

template <class T>
Mat<T> log_map(const Mat<T>& z, const Mat<T>& y) {
  const Mat<T> d = mobius_add(Mat<T>(-z), y);
  const Vec<T> dn = norms(d), z2 = sq_norms(z);
  Mat<T> out(d.rows(), d.cols());
  for (Index b = 0; b < d.rows(); ++b) {
    const T m = clamp(dn(b), kAtanhClamp, 1.0 - kAtanhClamp);
    const T lz = T(2) / clamp_min(T(1) - z2(b), kOneMinusR2Min);
    out.row(b) = (T(2) * atanh_(m) / (m * lz)) * d.row(b);
  }
  return out;
}

// Gamma(z)[v, v] = (4 <z,v> v - 2 |v|^2 z) / max(1 - |z|^2, 1e-5)
template <class T>
Mat<T> christoffel(const Mat<T>& z, const Mat<T>& v) {
  const Vec<T> zv = dots(z, v), v2 = sq_norms(v), z2 = sq_norms(z);
  Mat<T> out(z.rows(), z.cols());
  for (Index b = 0; b < z.rows(); ++b) {
    const T den = clamp_min(T(1) - z2(b), kOneMinusR2Min);
    out.row(b) = (T(4) * zv(b) * v.row(b) - T(2) * v2(b) * z.row(b)) / den;
  }
  return out;
}

// z * min(0.99 / max(|z|, 1e-6), 1)
template <class T>
Mat<T> project_to_ball(const Mat<T>& z) {
  const Vec<T> n = norms(z);
  Mat<T> out(z.rows(), z.cols());
  for (Index b = 0; b < z.rows(); ++b)
    out.row(b) = clamp_max(T(kProjectRadius) / clamp_min(n(b), kProjectNormMin), 1.0) * z.row(b);
  return out;
}

// Whether project_to_ball changes row b (the "hit the clamp" event of the CFL study).
template <class T>
bool projection_clamps(const Mat<T>& z, Index b) {
  return value_of(T(kProjectRadius) / clamp_min(T(z.row(b).norm()), kProjectNormMin)) < 1.0;
}

// x / max(|x|, 1e-12), one row at a time.
template <class T>
Mat<T> normalize(const Mat<T>& x) {
  const Vec<T> n = norms(x);
  Mat<T> out(x.rows(), x.cols());
  for (Index b = 0; b < x.rows(); ++b) out.row(b) = x.row(b) / clamp_min(n(b), kNormalizeMin);
  return out;
}

// Waypoints exp_a((k/N) log_a(b)), k = 0..N; result[k] is a [B, D] batch.
template <class T>
std::vector<Mat<T>> geodesic_interpolation(const Mat<T>& a, const Mat<T>& b, int n) {
  const Mat<T> v = log_map(a, b);
  std::vector<Mat<T>> w;
  w.reserve(n + 1);
  for (int k = 0; k <= n; ++k) w.push_back(exp_map(a, Mat<T>(v * T(double(k) / double(n)))));
  return w;
}

// p_k = log_{w_k}(w_{k+1}) / h, k = 0..N-1.
template <class T>
std::vector<Mat<T>> momentum_targets(const std::vector<Mat<T>>& w, double h) {
  std::vector<Mat<T>> p;
  for (size_t k = 0; k + 1 < w.size(); ++k) p.push_back(log_map(w[k], w[k + 1]) / T(h));
  return p;
}

}  // namespace cwm::geom
