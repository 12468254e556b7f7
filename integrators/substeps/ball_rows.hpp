// Poincare-ball operations on one point at a time, for the sub-steps' inner loops: no heap
// allocation per row, and both factor conventions of metric.hpp. The `reference` forms repeat
// the arithmetic of geometry/poincare.hpp operation for operation (same epsilons, same order),
// so a sub-step written with them reproduces the batch functions; the `exact` forms drop every
// epsilon.
//
// Every vector argument is a row (1 x D) expression; results are written into `out`, which may
// alias neither input unless stated.
#pragma once
#include "integrators/substeps/metric.hpp"

namespace cwm::ball {

// x (+) y: ((1 + 2<x,y> + |y|^2) x + (1 - |x|^2) y) / (1 + 2<x,y> + |x|^2 |y|^2 [+ 1e-5]).
// `out` may alias x or y (every scalar is read before the first write).
template <class T, class X, class Y, class O>
void mobius_add(const X& x, const Y& y, O&& out, bool exact) {
  const T xy = x.dot(y), x2 = x.squaredNorm(), y2 = y.squaredNorm();
  const T a = T(1) + T(2) * xy + y2;
  const T c = T(1) - x2;
  T den = T(1) + T(2) * xy + x2 * y2;
  if (!exact) den += T(geom::kMobiusEps);
  out = (a * x + c * y) / den;
}

// exp_z(v): z (+) tanh(lambda_z |v| / 2) v / |v|, lambda_z = 2 / (1 - |z|^2).
// Reference: lambda_z = 2 / max(1 - |z|^2, 1e-5) and |v| clamped below at 1e-5.
// Exact: v = 0 gives z. `scratch` holds the scaled tangent vector; `out` may alias z.
template <class T, class Z, class V, class S, class O>
void exp_map(const Z& z, const V& v, S& scratch, O&& out, bool exact) {
  using std::sqrt;
  using std::tanh;
  const T z2 = z.squaredNorm();
  const T vn = sqrt(T(v.squaredNorm()));
  if (exact) {
    if (vn == T(0)) {
      out = z;
      return;
    }
    const T lz = T(2) / (T(1) - z2);
    scratch = (tanh(lz * vn / T(2)) / vn) * v;
  } else {
    const T lz = T(2) / clamp_min(T(1) - z2, geom::kOneMinusR2Min);
    const T n = clamp_min(vn, geom::kOneMinusR2Min);
    scratch = (tanh(lz * n / T(2)) / n) * v;
  }
  mobius_add<T>(z, scratch, out, exact);
}

// Gamma(z)[v, v] = (4 <z,v> v - 2 |v|^2 z) / (1 - |z|^2)   (reference: max(1 - |z|^2, 1e-5)).
template <class T, class Z, class V, class O>
void christoffel(const Z& z, const V& v, O&& out, bool exact) {
  const T zv = z.dot(v), v2 = v.squaredNorm(), z2 = z.squaredNorm();
  const T den = exact ? T(T(1) - z2) : clamp_min(T(1) - z2, geom::kOneMinusR2Min);
  out = (T(4) * zv * v - T(2) * v2 * z) / den;
}

// The reference's projection onto the ball of radius 0.99, in place (identity inside it).
template <class T, class Z>
void project(Z&& z) {
  using std::sqrt;
  const T n = sqrt(T(z.squaredNorm()));
  z *= clamp_max(T(geom::kProjectRadius) / clamp_min(n, geom::kProjectNormMin), 1.0);
}

// The gyration gyr[u, v] w of the Mobius gyrovector space (curvature -1), Ungar's closed form
//   gyr[u, v] w = w + 2 (A u + B v) / D,
//   A = -<u,w> |v|^2 + <v,w> + 2 <u,v> <v,w>,  B = -<v,w> |u|^2 - <u,w>,  D = 1 + 2 <u,v> + |u|^2 |v|^2,
// the rotation with u (+) (v (+) w) = (u (+) v) (+) gyr[u, v] w. `out` may alias w.
template <class T, class U, class V, class W, class O>
void gyration(const U& u, const V& v, const W& w, O&& out) {
  const T uw = u.dot(w), vw = v.dot(w), uv = u.dot(v), u2 = u.squaredNorm(), v2 = v.squaredNorm();
  const T A = -uw * v2 + vw + T(2) * uv * vw;
  const T B = -vw * u2 - uw;
  const T D = T(1) + T(2) * uv + u2 * v2;
  out = w + (T(2) / D) * (A * u + B * v);
}

}  // namespace cwm::ball
