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
// transported without being rescaled. When the reference's projection to radius 0.99 acts, p
// keeps its direction gyr[z0, y] p0 and its metric speed |p| / lambda at the projected point, so
// the drift conserves K exactly even then.
//
// Implementation: every variant moves z (and the geodesic drift p) inside span{z, p}. Each row
// is therefore one pass for the three dot products |z|^2, <z,p>, |p|^2, scalar algebra for the
// coefficients of the result in the basis (z, p) (Mobius addition, exp map, Christoffel term,
// squashing, projection and gyration all reduce to it), and one pass writing z (and p). The
// scalar algebra follows the reference's formulas and epsilons (REFERENCE.md 1, 4) exactly; only
// the order of the floating-point operations differs from the batch functions of
// geometry/poincare.hpp, by rounding (tests/integrators/drift_variants_test.cpp).
#pragma once
#include <stdexcept>
#include <vector>

#include "integrators/substeps/metric.hpp"
#include "integrators/substeps/squash.hpp"

namespace cwm {

enum class DriftVariant { Seed, Exp, Geodesic, Euclidean };

namespace detail {

// |a z + c p|^2 from the dot products of a row (clamped at 0 against rounding).
template <class T>
T span_sq(const T& a, const T& c, const T& zz, const T& zp, const T& pp) {
  const T s = a * a * zz + T(2) * a * c * zp + c * c * pp;
  return s < T(0) ? T(0) : s;
}

// The CFL velocity squashing factor X / (X + |w|).
template <class T>
T squash_factor(const T& norm, double X) {
  return T(X) / (T(X) + norm);
}

// z <- a z + c p on one row of length D.
template <class T>
void set_span(T* z, const T* p, Index D, const T& a, const T& c) {
  for (Index i = 0; i < D; ++i) z[i] = a * z[i] + c * p[i];
}

// The reference's projection factor min(0.99 / max(|x|, 1e-6), 1) for |x|^2 = n2.
template <class T>
T projection_factor(const T& n2) {
  using std::sqrt;
  return clamp_max(T(geom::kProjectRadius) / clamp_min(T(sqrt(n2)), geom::kProjectNormMin), 1.0);
}

// z <- project(exp_z(u)) with u = bz z + bp p (the tangent vector in the span), written back.
template <class T>
void exp_map_in_span(T* z, const T* p, Index D, const T& bz, const T& bp, const T& zz, const T& zp, const T& pp,
                     bool exact) {
  using std::sqrt;
  using std::tanh;
  const T un = sqrt(span_sq(bz, bp, zz, zp, pp));
  T k;
  if (exact) {
    if (un == T(0)) return;
    k = tanh((T(2) / (T(1) - zz)) * un / T(2)) / un;
  } else {
    const T lz = T(2) / clamp_min(T(1) - zz, geom::kOneMinusR2Min);
    const T n = clamp_min(un, geom::kOneMinusR2Min);
    k = tanh(lz * n / T(2)) / n;
  }
  // y = k u = cz z + cp p; z (+) y = ((1 + 2<z,y> + |y|^2) z + (1 - |z|^2) y) / den.
  const T cz = k * bz, cp = k * bp;
  const T zy = cz * zz + cp * zp, y2 = span_sq(cz, cp, zz, zp, pp);
  const T A = T(1) + T(2) * zy + y2, C = T(1) - zz;
  T den = T(1) + T(2) * zy + zz * y2;
  if (!exact) den += T(geom::kMobiusEps);
  const T ez = (A + C * cz) / den, ep = C * cp / den;
  const T f = projection_factor(span_sq(ez, ep, zz, zp, pp));
  set_span(z, p, D, T(f * ez), T(f * ep));
}

}  // namespace detail

template <class T>
void drift_seed(Mat<T>& z, const Mat<T>& p, double tau, double V_alg, Geometry g, const Vec<T>* scale = nullptr) {
  using std::sqrt;
  const Index D = z.cols();
  for (Index b = 0; b < z.rows(); ++b) {
    T* zr = &z(b, 0);
    const T* pr = &p(b, 0);
    const T zz = z.row(b).squaredNorm(), zp = z.row(b).dot(p.row(b)), pp = p.row(b).squaredNorm();
    if (g.flat()) {  // w = v = p
      T c = T(tau);
      if (V_alg > 0) c *= detail::squash_factor(T(sqrt(pp)), V_alg);
      detail::set_span(zr, pr, D, T(1), c);
      continue;
    }
    // v = g p; w = v - (tau/2) Gamma(z)[v, v] = ap p + az z.
    const T gi = scale ? inverse_metric_scaled(zz, g, (*scale)(b)) : inverse_metric_at(zz, g);
    const T zv = gi * zp, v2 = gi * gi * pp;
    const T den = g.exact() ? T(T(1) - zz) : clamp_min(T(1) - zz, geom::kOneMinusR2Min);
    T ap = gi - T(tau / 2.0) * (T(4) * zv * gi) / den;
    T az = T(tau / 2.0) * (T(2) * v2) / den;
    if (V_alg > 0) {
      const T s = detail::squash_factor(T(sqrt(detail::span_sq(az, ap, zz, zp, pp))), V_alg);
      ap *= s, az *= s;
    }
    detail::exp_map_in_span(zr, pr, D, T(T(tau) * az), T(T(tau) * ap), zz, zp, pp, g.exact());
  }
}

template <class T>
void drift_exp(Mat<T>& z, const Mat<T>& p, double tau, double V_alg, Geometry g, const Vec<T>* scale = nullptr) {
  using std::sqrt;
  const Index D = z.cols();
  for (Index b = 0; b < z.rows(); ++b) {
    T* zr = &z(b, 0);
    const T* pr = &p(b, 0);
    const T zz = z.row(b).squaredNorm(), zp = z.row(b).dot(p.row(b)), pp = p.row(b).squaredNorm();
    T ap = scale ? inverse_metric_scaled(zz, g, (*scale)(b)) : inverse_metric_at(zz, g);  // w = lambda^-2 p
    if (V_alg > 0) ap *= detail::squash_factor(T(ap * sqrt(pp)), V_alg);
    if (g.flat()) {
      detail::set_span(zr, pr, D, T(1), T(T(tau) * ap));
    } else {
      detail::exp_map_in_span(zr, pr, D, T(0), T(T(tau) * ap), zz, zp, pp, g.exact());
    }
  }
}

template <class T>
void drift_euclidean(Mat<T>& z, const Mat<T>& p, double tau, double V_alg, Geometry g, const Vec<T>* scale = nullptr) {
  using std::sqrt;
  const Index D = z.cols();
  for (Index b = 0; b < z.rows(); ++b) {
    T* zr = &z(b, 0);
    const T* pr = &p(b, 0);
    const T zz = z.row(b).squaredNorm(), zp = z.row(b).dot(p.row(b)), pp = p.row(b).squaredNorm();
    T ap = scale ? inverse_metric_scaled(zz, g, (*scale)(b)) : inverse_metric_at(zz, g);
    if (V_alg > 0) ap *= detail::squash_factor(T(ap * sqrt(pp)), V_alg);
    const T c = T(tau) * ap;
    const T f = g.flat() ? T(1) : detail::projection_factor(detail::span_sq(T(1), c, zz, zp, pp));
    detail::set_span(zr, pr, D, f, T(f * c));
  }
}

namespace detail {

// The geodesic flow of one row in the basis of its span: z1 = fz z + fp p, p1 = qz z + qp p.
template <class T>
struct GeodesicRowMap {
  T fz, fp, qz, qp;
};

// The row algebra of the geodesic drift after tanh: from the dot products |z|^2, <z,p>, |p|^2,
// pn = |p| > 0 and th = tanh(s tau / 2) to the coefficients of the result in the basis (z, p).
// No calls and no branches other than selects, so a loop over rows vectorises.
template <class T>
GeodesicRowMap<T> geodesic_row_map(const T& zz, const T& zp, const T& pp, const T& pn, const T& th) {
  const T lambda0 = T(2) / (T(1) - zz);
  // y = kappa p; z1 = z (+) y = ez z + ep p (exact Mobius addition).
  const T kappa = th / pn;
  const T zy = kappa * zp, y2 = kappa * kappa * pp;
  const T C = T(1) - zz;
  const T den = T(1) + T(2) * zy + zz * y2;
  const T ez = (T(1) + T(2) * zy + y2) / den, ep = C * kappa / den;
  // gyr[z, y] p = p + 2 (A z + B y) / den with <z,p>, <y,p> = kappa |p|^2, <z,y>, |z|^2, |y|^2.
  const T yp = kappa * pp;
  const T Ag = -zp * y2 + yp + T(2) * zy * yp;
  const T Bg = -yp * zz - zp;
  const T z1 = span_sq(ez, ep, zz, zp, pp);
  const T f = projection_factor(z1);
  // lambda(z1) / lambda(z) at the point z actually lands on: f^2 z1 after the projection
  // (f = 1 exactly when it does not act). Scaling by lambda at the unprojected z1 instead would
  // pump energy: each projected step would multiply K by (lambda(z1) / lambda(0.99))^2, which
  // grows |p| exponentially at the clamp and overflows once tanh saturates (z1 = 1).
  const T scale = (T(2) / (T(1) - f * f * z1)) / lambda0;
  return {f * ez, f * ep, scale * T(2) * Ag / den, scale * (T(1) + T(2) * Bg * kappa / den)};
}

}  // namespace detail

// The exact geodesic flow of 1/2 lambda^-2 |p|^2 over tau (derivation at the top of the file).
//
// Passes over the batch, so the row algebra runs across rows: the dot products per row; tanh's
// argument; tanh; the coefficients (detail::geodesic_row_map); the update z <- fz z + fp p,
// p <- qz z + qp p per row. The argument and coefficient loops have no calls and vectorise. Every
// row gets the same floating-point operations as a one-pass loop would give it.
//
// `scale` (per row, optional): the risk-adaptive metric's s, frozen over the drift (REFERENCE.md 8,
// R3). The metric (lambda s)^2 with s constant is the base metric times s^2: same geodesics, and
// the flow of 1/2 (lambda s)^-2 |p|^2 over tau is the base flow over tau / s^2 (Hamilton's
// equations divided by s^2). This is cwm's extension, not a reference path: the reference runs the
// risk metric on its own (seed) drift only. V_alg squashes the adapted velocity |p| / (lambda s)^2.
template <class T>
void drift_geodesic(Mat<T>& z, Mat<T>& p, double tau, double V_alg, Geometry g, const Vec<T>* scale = nullptr) {
  using std::sqrt;
  using std::tanh;
  const Index B = z.rows(), D = z.cols();
  if (g.flat()) {
    for (Index b = 0; b < B; ++b) {
      T c = T(tau);
      if (V_alg > 0) c *= detail::squash_factor(T(p.row(b).norm()), V_alg);
      detail::set_span(&z(b, 0), static_cast<const T*>(&p(b, 0)), D, T(1), c);
    }
    return;
  }
  std::vector<T> zz(B), zp(B), pp(B), pn(B), th(B);
  for (Index b = 0; b < B; ++b)
    zz[b] = z.row(b).squaredNorm(), zp[b] = z.row(b).dot(p.row(b)), pp[b] = p.row(b).squaredNorm();
  if (!scale) {
    const T *__restrict zz_ = zz.data(), *__restrict pp_ = pp.data();
    T *__restrict pn_ = pn.data(), *__restrict th_ = th.data();
    for (Index b = 0; b < B; ++b) {
      pn_[b] = sqrt(pp_[b]);
      const T lambda0 = T(2) / (T(1) - zz_[b]);
      T speed = pn_[b] / lambda0;  // metric speed lambda |v|, v = lambda^-2 p
      if (V_alg > 0) speed *= detail::squash_factor(T(speed / lambda0), V_alg);  // |v| = speed / lambda
      th_[b] = speed * T(tau) / T(2);
    }
  } else {  // the flow over tau / s^2; the squash acts on the adapted velocity |v| / s^2
    for (Index b = 0; b < B; ++b) {
      pn[b] = sqrt(pp[b]);
      const T lambda0 = T(2) / (T(1) - zz[b]), s2 = (*scale)(b) * (*scale)(b);
      T speed = pn[b] / lambda0;
      if (V_alg > 0) speed *= detail::squash_factor(T(speed / lambda0 / s2), V_alg);
      th[b] = speed * T(tau) / (T(2) * s2);
    }
  }
  for (Index b = 0; b < B; ++b) th[b] = tanh(th[b]);
  std::vector<T> fz(B), fp(B), qz(B), qp(B);
  {
    // Distinct buffers: __restrict lets the compiler vectorise without run-time alias checks.
    const T *__restrict zz_ = zz.data(), *__restrict zp_ = zp.data(), *__restrict pp_ = pp.data(),
                        *__restrict pn_ = pn.data(), *__restrict th_ = th.data();
    T *__restrict fz_ = fz.data(), *__restrict fp_ = fp.data(), *__restrict qz_ = qz.data(), *__restrict qp_ = qp.data();
    for (Index b = 0; b < B; ++b) {
      const T n = pn_[b] == T(0) ? T(1) : pn_[b];  // rows with K = 0 are skipped below
      const detail::GeodesicRowMap<T> c = detail::geodesic_row_map(zz_[b], zp_[b], pp_[b], n, th_[b]);
      fz_[b] = c.fz, fp_[b] = c.fp, qz_[b] = c.qz, qp_[b] = c.qp;
    }
  }
  for (Index b = 0; b < B; ++b) {
    if (pn[b] == T(0)) continue;  // K = 0: the flow stands still
    T* zr = &z(b, 0);
    T* pr = &p(b, 0);
    for (Index i = 0; i < D; ++i) {
      const T zi = zr[i], pi = pr[i];
      zr[i] = fz[b] * zi + fp[b] * pi;
      pr[i] = qz[b] * zi + qp[b] * pi;
    }
  }
}

// `scale` (per row, optional): the risk-adaptive metric's s (REFERENCE.md 8), so the velocity is
// p / ((lambda s)^2 + eps); the geodesic drift runs the exact flow of the frozen metric (lambda s)^2.
template <class T>
void drift(Mat<T>& z, Mat<T>& p, double tau, DriftVariant variant, double V_alg, Geometry g, const Vec<T>* scale = nullptr) {
  switch (variant) {
    case DriftVariant::Seed: return drift_seed(z, p, tau, V_alg, g, scale);
    case DriftVariant::Exp: return drift_exp(z, p, tau, V_alg, g, scale);
    case DriftVariant::Euclidean: return drift_euclidean(z, p, tau, V_alg, g, scale);
    case DriftVariant::Geodesic:
      return drift_geodesic(z, p, tau, V_alg, g, scale);
  }
  throw std::invalid_argument("unknown drift variant");
}

}  // namespace cwm
