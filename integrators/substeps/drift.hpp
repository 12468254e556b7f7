// A: the position drift over a time tau (tau = f h for a sub-step "A/..." of weight f).
//   seed       REFERENCE.md 4 step 3: v = lambda^-2 p, w = v - (tau/2) Gamma(z)[v, v], squashed by
//              V_alg when > 0, z <- project(exp_z(tau w)); p unchanged
//   exp        the exponential map of v = lambda^-2 p without the Christoffel correction; p unchanged
//   geodesic   the exact flow of the kinetic energy K = 1/2 lambda^-2 |p|^2 (derivation below):
//              z moves along the geodesic by exp_z(tau v), p is carried along with it so that
//              p = lambda^2 dz/dt holds at the end
//   euclidean  z <- z + tau lambda^-2 p (projected on the ball); p unchanged
// On the flat metric every variant is z <- z + tau p (seed and exp also squash by V_alg).
//
// The exact geodesic flow of K on the Poincare ball (curvature -1, lambda = 2 / (1 - |z|^2)).
//
// Hamilton's equations of K are dz/dt = lambda^-2 p, dp/dt = -1/2 |p|^2 grad(lambda^-2): the
// cogeodesic flow of the metric lambda^2 I. So z(t) is a geodesic, its metric speed
// s = lambda |dz/dt| = |p| / lambda (= sqrt(2K)) is constant, and p(t) = lambda(z(t))^2 dz/dt.
//
// Position. A geodesic with initial point z0 and velocity v0 = lambda0^-2 p0 is
// z(t) = exp_z0(t v0) = z0 (+) y(t),  y(t) = tanh(s t / 2) u,  u = p0 / |p0|,
// because y -> z0 (+) y is an isometry mapping 0 to z0 and t -> tanh(s t / 2) u is the geodesic
// through the origin with speed s (its hyperbolic distance from 0 is 2 atanh|y| = s t).
//
// Momentum. Differentiate z(t) = z0 (+) y(t). The left gyroassociative law
// z0 (+) (y (+) d) = (z0 (+) y) (+) gyr[z0, y] d with y (+) d = y + (1 - |y|^2) d + O(d^2)
// (and the same first-order expansion at z0 (+) y) gives the differential of the translation,
//   d/dy (z0 (+) y) . w = ((1 - |z|^2) / (1 - |y|^2)) gyr[z0, y] w = (lambda_y / lambda_z) gyr[z0, y] w.
// With dy/dt = (s / 2) (1 - |y|^2) u = (s / lambda_y) u this is
//   dz/dt = (s / lambda_z) gyr[z0, y] u,   so   p = lambda_z^2 dz/dt = (lambda_z / lambda0) gyr[z0, y] p0.
// The gyration is a rotation, so |p| / lambda = |p0| / lambda0: K is conserved, as it must be.
// Both z and p lie in span{z0, p0}, and every quantity is a dot product and an axpy: the exact
// flow costs less than the seed drift. A negative tau runs the flow backwards (tanh is odd).
//
// The geodesic drift always uses the exact factors: it is the exact flow of the continuous
// model, so the reference's epsilons have no meaning for it. If V_alg > 0 the speed is
// squashed as the velocity is in the other variants (|v| -> V_alg |v| / (V_alg + |v|)), and p is
// transported without being rescaled.
#pragma once
#include <stdexcept>

#include "integrators/substeps/ball_rows.hpp"
#include "integrators/substeps/squash.hpp"

namespace cwm {

enum class DriftVariant { Seed, Exp, Geodesic, Euclidean };

namespace detail {
// The CFL velocity squashing of one row, psi_X(w) = X w / (X + |w|).
template <class T, class W>
void squash_row(W&& w, double X) {
  using std::sqrt;
  const T n = sqrt(T(w.squaredNorm()));
  w = (T(X) / (T(X) + n)) * w;
}
}  // namespace detail

template <class T>
void drift_seed(Mat<T>& z, const Mat<T>& p, double tau, double V_alg, Geometry g) {
  const Index D = z.cols();
  RowVec<T> v(D), w(D), gam(D), s(D);
  for (Index b = 0; b < z.rows(); ++b) {
    auto zb = z.row(b);
    v = inverse_metric_at(T(zb.squaredNorm()), g) * p.row(b);
    if (g.flat()) {
      w = v;
    } else {
      ball::christoffel<T>(zb, v, gam, g.exact());
      w = v - T(tau / 2.0) * gam;
    }
    if (V_alg > 0) detail::squash_row<T>(w, V_alg);
    if (g.flat()) {
      zb += T(tau) * w;
    } else {
      v = T(tau) * w;
      ball::exp_map<T>(zb, v, s, zb, g.exact());
      ball::project<T>(zb);
    }
  }
}

template <class T>
void drift_exp(Mat<T>& z, const Mat<T>& p, double tau, double V_alg, Geometry g) {
  const Index D = z.cols();
  RowVec<T> w(D), s(D);
  for (Index b = 0; b < z.rows(); ++b) {
    auto zb = z.row(b);
    w = inverse_metric_at(T(zb.squaredNorm()), g) * p.row(b);
    if (V_alg > 0) detail::squash_row<T>(w, V_alg);
    if (g.flat()) {
      zb += T(tau) * w;
    } else {
      w *= T(tau);
      ball::exp_map<T>(zb, w, s, zb, g.exact());
      ball::project<T>(zb);
    }
  }
}

template <class T>
void drift_euclidean(Mat<T>& z, const Mat<T>& p, double tau, double V_alg, Geometry g) {
  const Index D = z.cols();
  RowVec<T> w(D);
  for (Index b = 0; b < z.rows(); ++b) {
    auto zb = z.row(b);
    w = inverse_metric_at(T(zb.squaredNorm()), g) * p.row(b);
    if (V_alg > 0) detail::squash_row<T>(w, V_alg);
    zb += T(tau) * w;
    if (!g.flat()) ball::project<T>(zb);
  }
}

// The exact geodesic flow of 1/2 lambda^-2 |p|^2 over tau (derivation at the top of the file).
template <class T>
void drift_geodesic(Mat<T>& z, Mat<T>& p, double tau, double V_alg, Geometry g) {
  using std::sqrt;
  using std::tanh;
  const Index D = z.cols();
  if (g.flat()) {
    RowVec<T> w(D);
    for (Index b = 0; b < z.rows(); ++b) {
      w = p.row(b);
      if (V_alg > 0) detail::squash_row<T>(w, V_alg);
      z.row(b) += T(tau) * w;
    }
    return;
  }
  const Geometry exact{Metric::Poincare, MetricFactors::Exact};
  RowVec<T> y(D), z0(D);
  for (Index b = 0; b < z.rows(); ++b) {
    auto zb = z.row(b);
    auto pb = p.row(b);
    const T pn = sqrt(T(pb.squaredNorm()));
    if (pn == T(0)) continue;  // K = 0: the flow stands still
    const T lambda0 = conformal_at(T(zb.squaredNorm()), exact);
    T speed = pn / lambda0;  // metric speed s = lambda |v|, v = lambda^-2 p
    if (V_alg > 0) {
      const T vn = speed / lambda0;  // Euclidean |v|
      speed *= T(V_alg) / (T(V_alg) + vn);
    }
    y = (tanh(speed * T(tau) / T(2)) / pn) * pb;
    z0 = zb;
    ball::mobius_add<T>(z0, y, zb, true);
    ball::gyration<T>(z0, y, pb, pb);
    pb *= conformal_at(T(zb.squaredNorm()), exact) / lambda0;
    ball::project<T>(zb);
  }
}

template <class T>
void drift(Mat<T>& z, Mat<T>& p, double tau, DriftVariant variant, double V_alg, Geometry g) {
  switch (variant) {
    case DriftVariant::Seed: return drift_seed(z, p, tau, V_alg, g);
    case DriftVariant::Exp: return drift_exp(z, p, tau, V_alg, g);
    case DriftVariant::Euclidean: return drift_euclidean(z, p, tau, V_alg, g);
    case DriftVariant::Geodesic: return drift_geodesic(z, p, tau, V_alg, g);
  }
  throw std::invalid_argument("unknown drift variant");
}

}  // namespace cwm
