#include "grad/model_tape.hpp"

#include "geometry/poincare_backward.hpp"
#include "integrators/substeps/squash.hpp"

namespace cwm::grad {

ModelPlans form_plans(const ModelConfig& c, const WorldModelParams<double>& w) {
  ModelPlans P;
  P.cfg = &c, P.w = &w;
  static_cast<WorldModelPlans<double>&>(P) = form_world_model_plans<double>(c, w, &P.tapes);
  return P;
}

void plans_backward(const ModelPlans& P, const PlanGrads& pg, Gradients& out) {
  form_world_model_plans_backward<double>(*P.cfg, *P.w, P, P.tapes, pg, out.tensors());
}

namespace {
// The query features' and the conformal factor's cotangents of the heads evaluated at z, to z.
void features_to_z(const M& z, const M& dfeats, const V& dlz, M& dz) {
  nn::query_features_backward(z, dfeats, dz);
  geom::conformal_factor_vjp(z, dlz, dz);
}
}  // namespace

// ---- field: the potential net and the control, then the kick ------------------------------------

void field_forward(const ModelPlans& P, const M& z, const M& a, const M& rw, double F_max, FieldEval& e) {
  const ModelConfig& c = *P.cfg;
  e.z = z;
  e.feats = nn::query_features(z);
  e.lz = geom::conformal_factor(z);
  potential_net<double>(c, P, z, rw, e.feats, e.force, e.phi, &e.potential);
  e.control_out = control_field<double>(c, P, z, a, rw, &e.feats, &e.control);
  e.raw_kick = e.force - e.control_out;
  e.kick = e.raw_kick;
  if (F_max > 0) squash_rows(e.kick, F_max);
}

void field_backward(const ModelPlans& P, const FieldEval& e, const M& a, const M& rw, double F_max,
                    const FieldSeeds& s, PlanGrads& pg, M& dz, M* drw) {
  const ModelConfig& c = *P.cfg;
  const Index B = e.z.rows(), D = e.z.cols();
  M draw = M::Zero(B, D);
  if (F_max > 0) geom::squash_rows_vjp(e.raw_kick, F_max, s.dkick, draw);
  else draw = s.dkick;
  const M dforce = s.dforce + draw;
  M dfeats = M::Zero(B, e.feats.cols());
  V dlz = V::Zero(B);
  potential_net_backward<double>(c, P, e.z, e.lz, rw, e.feats, e.potential, dforce, s.dphi, pg, dz, {&dfeats, &dlz, drw});
  // kick = force - u
  control_field_backward<double>(c, P, e.lz, a, rw, e.feats, e.control, M(-draw), pg, {&dfeats, &dlz, drw});
  features_to_z(e.z, dfeats, dlz, dz);
}

// ---- curl --------------------------------------------------------------------------------------

void curl_forward(const ModelPlans& P, const FieldEval& at, const M& a, CurlEval& c) {
  c.F = curl_field<double>(*P.cfg, P, at.z, a, &at.feats, &c);
}

void curl_backward(const ModelPlans& P, const FieldEval& at, const M& a, const CurlEval& c, const M& dF, PlanGrads& pg,
                   M& dz) {
  const Index B = at.z.rows();
  M dfeats = M::Zero(B, at.feats.cols());
  V dlz = V::Zero(B);
  curl_field_backward<double>(P, at.lz, a, at.feats, c, dF, pg, {&dfeats, &dlz, nullptr});
  features_to_z(at.z, dfeats, dlz, dz);
}

// ---- chart predictor ---------------------------------------------------------------------------

void chart_forward(const ModelPlans& P, const M& z, const M& a, const M& rw, ChartEval& c) {
  c.z = z;
  c.feats = nn::query_features(z);
  c.lz = geom::conformal_factor(z);
  chart_logits<double>(P, z, a, rw, &c.feats, &c);
}

void chart_backward(const ModelPlans& P, const ChartEval& c, const M& a, const M& rw, const M& dlogits, PlanGrads& pg,
                    M* dz, M* drw) {
  const Index B = c.z.rows();
  M dfeats = M::Zero(B, c.feats.cols());
  V dlz = V::Zero(B);
  chart_logits_backward<double>(P, c.lz, a, rw, c.feats, c, dlogits, pg, {&dfeats, &dlz, drw});
  if (dz) features_to_z(c.z, dfeats, dlz, *dz);
}

// ---- critic ------------------------------------------------------------------------------------

M critic_forward(const ModelPlans& P, const M& z, const M& rw, FieldEval* keep) {
  FieldEval local;
  FieldEval& e = keep ? *keep : local;
  e.z = z;
  e.feats = nn::query_features(z);
  e.lz = geom::conformal_factor(z);
  return critic_value<double>(P, z, rw, &e.feats, &e.potential.critic);
}

void critic_backward(const ModelPlans& P, const FieldEval& e, const M& rw, const M& dV, PlanGrads& pg, M* drw) {
  // The points are constants: the feature and conformal-factor cotangents are not needed.
  critic_value_backward<double>(P, e.lz, rw, e.feats, e.potential.critic, dV, pg, {nullptr, nullptr, drw});
}

// ---- momentum init -----------------------------------------------------------------------------

M momentum_init_forward(const ModelPlans& P, const M& z) { return momentum_init<double>(P, z); }

void momentum_init_backward(const ModelPlans& P, const M& z, const M& dp, PlanGrads& pg, M* dz) {
  cwm::momentum_init_backward<double>(P, z, dp, pg, dz);
}

}  // namespace cwm::grad
