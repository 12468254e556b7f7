// CovariantPotentialNet (REFERENCE.md 3): the critic head v_critic_attn -> [v_force_out, v_out]
// and the risk head psi_risk_attn -> [psi_force_out, psi_out] over one plan each, assembled with
// the analytic drive U(r) = -2 atanh(r), r = clamp(|z|, 1e-6, 1 - 1e-6):
//   force = alpha dU + (1 - alpha) f_V + gamma_risk f_Psi,  phi = alpha U + (1 - alpha) V + gamma_risk Psi.
// Written once for every scalar: WorldModel<T> calls it without a tape, the gradient tape with one
// (its reverse pass: potential_net_backward.hpp). force_terms (REFERENCE-v2.md 3) is a different
// order of the same additions and is WorldModel::force_terms.
#pragma once
#include "core/scalar.hpp"
#include "geometry/poincare.hpp"
#include "model/model_plans.hpp"

namespace cwm {

template <class T>
struct PotentialTape {
  HeadTape<T> critic, risk;
};

// force [B, D] and phi [B, 1] at z with chart weights rw [B, K]; q = query_features(z).
template <class T>
void potential_net(const ModelConfig& c, const WorldModelPlans<T>& P, const Mat<T>& z, const Mat<T>& rw, const Mat<T>& q,
                   Mat<T>& force, Mat<T>& phi, PotentialTape<T>* tape = nullptr) {
  const Index B = z.rows(), D = z.cols();
  const T a = T(c.alpha_potential), gr = T(c.gamma_risk);
  const Mat<T> fv = head_forward<T>(P.critic, z, nullptr, &rw, &q, tape ? &tape->critic : nullptr);  // [B, D + 1]
  const Mat<T> fr = head_forward<T>(P.risk, z, nullptr, &rw, &q, tape ? &tape->risk : nullptr);
  const Vec<T> n = geom::norms(z);
  force.resize(B, D);
  phi.resize(B, 1);
  for (Index b = 0; b < B; ++b) {
    const T r = clamp(n(b), 1e-6, 1.0 - 1e-6);
    const T U = T(-2) * atanh_(r);
    const T g = T(-2) / (r * (T(1) - r * r));  // dU = g z
    force.row(b) = a * g * z.row(b) + (T(1) - a) * fv.row(b).head(D) + gr * fr.row(b).head(D);
    phi(b, 0) = a * U + (T(1) - a) * fv(b, D) + gr * fr(b, D);
  }
}

// The critic alone: V = v_out(v_critic_attn(...)) [B, 1] (the screened-Poisson loss's V; V2's
// task value). `feats`: query_features(z) or null.
template <class T>
Mat<T> critic_value(const WorldModelPlans<T>& P, const Mat<T>& z, const Mat<T>& rw, const Mat<T>* feats = nullptr,
                    HeadTape<T>* tape = nullptr) {
  return head_forward<T>(P.critic, z, nullptr, &rw, feats, tape).rightCols(1);
}

}  // namespace cwm
