// The Hutchinson finite-difference estimate of the Laplace-Beltrami operator on the Poincare
// ball (REFERENCE.md 6, design 7 "Screened Poisson PDE loss"), for any scalar field V:
//
//   tr  = sum_k (V(z + eps r_k) - 2 V(z) + V(z - eps r_k)) / (n eps^2)     (Rademacher probes r_k)
//   g   = |z| (V(z + eps zhat) - V(z - eps zhat)) / (2 eps),  zhat = z / max(|z|, 1e-8)
//   o   = max(1 - |z|^2, 1e-6)
//   Lap = (o/2)^2 (tr + (D - 2) (2/o) g)
//
// V is called once, on the whole stencil (2n + 3 points per input point), as the reference
// does. The stencil/combination split lets a reverse pass evaluate V's derivative on the same
// stencil: the estimate is linear in the stencil values.
#pragma once
#include <vector>

#include "core/scalar.hpp"
#include "core/types.hpp"

namespace cwm::loss {

inline constexpr double kLaplacianEps = 1e-3;
inline constexpr double kZhatNormMin = 1e-8;

// Stencil rows, M points each: [z + eps r_0, ..., z + eps r_{n-1}, z - eps r_0, ..., z - eps r_{n-1},
// z, z + eps zhat, z - eps zhat].
template <class T>
Mat<T> laplacian_stencil(const Mat<T>& z, const std::vector<Mat<T>>& probes, double eps) {
  const Index M = z.rows(), D = z.cols(), n = Index(probes.size());
  Mat<T> s((2 * n + 3) * M, D);
  for (Index k = 0; k < n; ++k) {
    s.middleRows(k * M, M) = z + T(eps) * probes[size_t(k)];
    s.middleRows((n + k) * M, M) = z - T(eps) * probes[size_t(k)];
  }
  Mat<T> zhat(M, D);
  for (Index b = 0; b < M; ++b) {
    using std::sqrt;
    zhat.row(b) = z.row(b) / clamp_min(T(sqrt(z.row(b).squaredNorm())), kZhatNormMin);
  }
  s.middleRows(2 * n * M, M) = z;
  s.middleRows((2 * n + 1) * M, M) = z + T(eps) * zhat;
  s.middleRows((2 * n + 2) * M, M) = z - T(eps) * zhat;
  return s;
}

template <class T>
struct LaplacianEstimate {
  Vec<T> laplacian;  // [M]
  Vec<T> value;      // V(z) [M]
};

// The combination of the stencil values V_all [(2n+3) M] at the points z [M, D].
template <class T>
LaplacianEstimate<T> laplacian_from_stencil(const Mat<T>& z, const Vec<T>& V_all, Index n, double eps) {
  const Index M = z.rows(), D = z.cols();
  LaplacianEstimate<T> r;
  r.laplacian.resize(M);
  r.value = V_all.segment(2 * n * M, M);
  for (Index b = 0; b < M; ++b) {
    using std::sqrt;
    const T v0 = V_all(2 * n * M + b);
    T tr = T(0);
    for (Index k = 0; k < n; ++k) tr += V_all(k * M + b) - T(2) * v0 + V_all((n + k) * M + b);
    tr = tr / T(double(n) * eps * eps);
    const T zn = sqrt(z.row(b).squaredNorm());
    const T g = zn * (V_all((2 * n + 1) * M + b) - V_all((2 * n + 2) * M + b)) / T(2 * eps);
    const T o = clamp_min(T(1) - z.row(b).squaredNorm(), 1e-6);
    const T q = o / T(2);
    r.laplacian(b) = q * q * (tr + T(double(D - 2)) * (T(2) / o) * g);
  }
  return r;
}

// The reverse of laplacian_from_stencil for fixed points: dV_all += J^T (dlap, dvalue).
template <class T>
void laplacian_from_stencil_vjp(const Mat<T>& z, Index n, double eps, const Vec<T>& dlap, const Vec<T>& dvalue,
                                Vec<T>& dV_all) {
  const Index M = z.rows(), D = z.cols();
  for (Index b = 0; b < M; ++b) {
    using std::sqrt;
    const T o = clamp_min(T(1) - z.row(b).squaredNorm(), 1e-6);
    const T q2 = (o / T(2)) * (o / T(2));
    const T dtr = dlap(b) * q2 / T(double(n) * eps * eps);
    const T dg = dlap(b) * q2 * T(double(D - 2)) * (T(2) / o) * sqrt(z.row(b).squaredNorm()) / T(2 * eps);
    for (Index k = 0; k < n; ++k) {
      dV_all(k * M + b) += dtr;
      dV_all((n + k) * M + b) += dtr;
    }
    dV_all(2 * n * M + b) += dvalue(b) - T(2 * double(n)) * dtr;
    dV_all((2 * n + 1) * M + b) += dg;
    dV_all((2 * n + 2) * M + b) -= dg;
  }
}

// The estimator on its own: V_func maps a batch of points [R, D] to values (a Vec<T> [R] or a
// [R, 1] matrix); probes are n matrices [M, D] of +-1.
template <class T, class VFunc>
LaplacianEstimate<T> hyperbolic_laplacian(const VFunc& V_func, const Mat<T>& z, const std::vector<Mat<T>>& probes,
                                          double eps = kLaplacianEps) {
  const Mat<T> pts = laplacian_stencil(z, probes, eps);
  const auto V = V_func(pts);
  const Vec<T> v = Eigen::Map<const Vec<T>>(V.data(), pts.rows());
  return laplacian_from_stencil(z, v, Index(probes.size()), eps);
}

}  // namespace cwm::loss
