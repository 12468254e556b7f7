// Reverse mode of potential_net and critic_value (potential_net.hpp). The heads' cotangents of
// the query features, the conformal factor and the chart weights accumulate into `in`: a field
// evaluation chains them to z once, after the control's (grad::field_backward).
#pragma once
#include "model/model_plans_backward.hpp"
#include "model/potential_net.hpp"

namespace cwm {

// dforce [B, D], dphi [B, 1] at z (lz = lambda(z), feats = query_features(z)): dz += the analytic
// drive's part; the heads' input cotangents into `in`; plan cotangents into pg.
template <class T>
void potential_net_backward(const ModelConfig& c, const WorldModelPlans<T>& P, const Mat<T>& z, const Vec<T>& lz,
                            const Mat<T>& rw, const Mat<T>& feats, const PotentialTape<T>& t, const Mat<T>& dforce,
                            const Mat<T>& dphi, WorldModelPlanGrads<T>& pg, Mat<T>& dz, nn::AttendInputGrad<T> in) {
  const Index B = z.rows(), D = z.cols();
  const double al = c.alpha_potential, gr = c.gamma_risk;
  Mat<T> dfv(B, D + 1), dfr(B, D + 1);
  dfv.leftCols(D) = T(1.0 - al) * dforce;
  dfv.col(D) = T(1.0 - al) * dphi.col(0);
  dfr.leftCols(D) = T(gr) * dforce;
  dfr.col(D) = T(gr) * dphi.col(0);
  // The analytic drive alpha (g(r) z, U(r)), r = clamp(|z|, 1e-6, 1 - 1e-6).
  for (Index b = 0; b < B; ++b) {
    const T n = z.row(b).norm();
    const T r = clamp(n, 1e-6, 1.0 - 1e-6);
    const T q = r - r * r * r;
    const T g = T(-2) / q;
    dz.row(b) += T(al) * g * dforce.row(b);
    const T dg = T(al) * dforce.row(b).dot(z.row(b));
    const T dr = dg * T(2) * (T(1) - T(3) * r * r) / (q * q) + T(al) * dphi(b, 0) * (T(-2) / (T(1) - r * r));
    if (n >= T(1e-6) && n <= T(1.0 - 1e-6)) dz.row(b) += (dr / n) * z.row(b);
  }
  nn::attend_backward<T>(P.critic, lz, nullptr, &rw, feats, t.critic.att, t.critic.G, dfv, pg.critic, in);
  nn::attend_backward<T>(P.risk, lz, nullptr, &rw, feats, t.risk.att, t.risk.G, dfr, pg.risk, in);
}

// dV [B, 1] of critic_value: plan cotangents and the input cotangents `in` (any may be null).
template <class T>
void critic_value_backward(const WorldModelPlans<T>& P, const Vec<T>& lz, const Mat<T>& rw, const Mat<T>& feats,
                           const HeadTape<T>& t, const Mat<T>& dV, WorldModelPlanGrads<T>& pg, nn::AttendInputGrad<T> in) {
  const Index B = feats.rows(), D = P.critic.D;
  Mat<T> dout = Mat<T>::Zero(B, D + 1);
  dout.col(D) = dV.col(0);
  nn::attend_backward<T>(P.critic, lz, nullptr, &rw, feats, t.att, t.G, dout, pg.critic, in);
}

}  // namespace cwm
