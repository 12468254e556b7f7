#include "grad/exact_force.hpp"

namespace cwm::grad {

namespace {
// One potential-net head at (z, rw), taped on its only forward pass: the output [B, D+1] (its
// value is the last column) and d(sum_b value_b)/dz [B, D] from the reverse pass of that tape.
struct TapedHead {
  M out;
  M value_gradient;
};

TapedHead taped_head(const nn::AttentionPlan<double>& plan, const M& z, const M& rw, const M& feats, const V& lz) {
  const Index B = z.rows(), D = z.cols();
  M G;
  nn::AttentionResult<double> r = nn::attend<double>(plan, z, nullptr, &rw, &feats, &G);
  M dout = M::Zero(B, r.out.cols());
  dout.col(D).setOnes();
  nn::AttentionPlanGrad<double> scratch(plan);  // the weights' cotangents are not wanted here
  M dfeats = M::Zero(B, feats.cols()), dz = M::Zero(B, D);
  V dlz = V::Zero(B);
  nn::attend_backward<double>(plan, lz, nullptr, &rw, feats, r, G, dout, scratch, {&dfeats, &dlz, nullptr});
  nn::query_features_backward(z, dfeats, dz);
  geom::conformal_factor_vjp(z, dlz, dz);
  return {std::move(r.out), std::move(dz)};
}
}  // namespace

// The entries of WorldModel::force_terms, except that each head's output comes from its taped
// pass, so that every head runs forward once per evaluation (the values are those force_terms
// computes: the same plan and inputs; the direct force columns are not used).
ForceTerms<double> exact_force_terms(const WorldModel<double>& m, const ModelPlans& P, const M& z, const M& rw) {
  const M feats = nn::query_features(z);
  const V lz = geom::conformal_factor(z);
  const TapedHead critic = taped_head(P.critic, z, rw, feats, lz), risk = taped_head(P.risk, z, rw, feats, lz);
  ForceTerms<double> t;
  m.analytic_drive(z, t.analytic_potential, t.analytic_force);
  t.task_value = critic.out.rightCols(1), t.task_force_raw = critic.value_gradient;
  t.risk_value = risk.out.rightCols(1), t.risk_force_raw = risk.value_gradient;
  t.assemble(m.config().alpha_potential, m.config().gamma_risk);
  return t;
}

ForceTerms<double> exact_force_terms(const WorldModel<double>& m, const M& z, const M& rw) {
  const ModelPlans P = form_plans(m.config(), m.params());
  return exact_force_terms(m, P, z, rw);
}

}  // namespace cwm::grad
