// Reverse mode of the seed drift (drift.hpp, REFERENCE.md 4 step 3), the drift the gradient tape
// runs: z+ = project(exp_z(tau w)), w = squash_V_alg(v - (tau/2) Gamma(z)[v, v]), v = lambda^-2 p
// (with the risk metric's per-row scale s: v = p / ((lambda s)^2 + eps)). The intermediates are
// recomputed from (z, p) through the batch functions of geometry/poincare.hpp, whose vjps are in
// geometry/poincare_backward.hpp; drift_seed's span algebra agrees with them to rounding
// (tests/integrators/drift_variants_test.cpp), and the golden gradients were matched with this pass.
#pragma once
#include "geometry/poincare.hpp"
#include "geometry/poincare_backward.hpp"
#include "integrators/substeps/squash.hpp"

namespace cwm {

// drift_seed over tau from (z, p) with cotangent g of z+: dz, dp += J^T g. With the risk
// metric's `scale` s, also dscale += J^T g.
inline void drift_seed_backward(const Mat<double>& z, const Mat<double>& p, double tau, double V_alg,
                                const Mat<double>& g, Mat<double>& dz, Mat<double>& dp,
                                const Vec<double>* scale = nullptr, Vec<double>* dscale = nullptr) {
  const Index B = z.rows(), D = z.cols();
  // Forward intermediates, as drift_seed computes them (li2 = 1 / ((lambda s)^2 + eps) with a scale).
  const Vec<double> lz = geom::conformal_factor(z);
  Vec<double> li2 = geom::lambda_inv_sq(z);
  if (scale)
    for (Index b = 0; b < B; ++b) {
      const double lr = lz(b) * (*scale)(b);
      li2(b) = 1.0 / (lr * lr + geom::kLambdaInvSqEps);
    }
  const Mat<double> v = geom::scale_rows(li2, p);
  const Mat<double> w_pre = v - tau / 2.0 * geom::christoffel(z, v);
  Mat<double> w = w_pre;
  if (V_alg > 0) squash_rows(w, V_alg);
  const Mat<double> u = tau * w;
  const Mat<double> ze = geom::exp_map(z, u);
  Mat<double> dze = Mat<double>::Zero(B, D), du = Mat<double>::Zero(B, D);
  geom::project_to_ball_vjp(ze, g, dze);
  geom::exp_map_vjp(z, u, dze, &dz, &du);
  const Mat<double> dw = tau * du;
  Mat<double> dw_pre = Mat<double>::Zero(B, D);
  if (V_alg > 0) geom::squash_rows_vjp(w_pre, V_alg, dw, dw_pre);
  else dw_pre = dw;
  Mat<double> dv = dw_pre;
  geom::christoffel_vjp(z, v, Mat<double>(-tau / 2.0 * dw_pre), &dz, &dv);
  dp += geom::scale_rows(li2, dv);
  const Vec<double> dli2 = geom::dots(dv, p);
  if (!scale) {
    geom::lambda_inv_sq_vjp(z, dli2, dz);
    return;
  }
  Vec<double> dl(B);
  for (Index b = 0; b < B; ++b) {
    const double s = (*scale)(b), lr = lz(b) * s;
    const double dlr = dli2(b) * (-2.0 * lr * li2(b) * li2(b));
    dl(b) = dlr * s;
    (*dscale)(b) += dlr * lz(b);
  }
  geom::conformal_factor_vjp(z, dl, dz);
}

}  // namespace cwm
