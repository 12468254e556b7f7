// The world model's forward evaluations with what their reverse passes need kept ("taped"), and
// the reverse passes of one field evaluation. Everything here is double: derivatives of other
// scalar types come from forward mode (WorldModel<ceres::Jet>).
//
// The forwards and backwards of the sub-modules themselves live beside each other in lib/model
// (potential_net, control, curl_field, chart_target, momentum_init, model_plans, each with its
// *_backward.hpp), written once for every scalar; WorldModel calls them without a tape, the
// functions here with one, and chain their cotangents to z. ModelPlans is the model's plans
// formed with their spectral-norm tapes (form_world_model_plans, as WorldModel::prepare() forms
// them without); PlanGrads accumulates the cotangents of the plan tensors over every evaluation of
// a loss; one plans_backward() at the end carries them to the weights.
#pragma once
#include "grad/gradients.hpp"
#include "model/chart_target_backward.hpp"
#include "model/control_backward.hpp"
#include "model/curl_field_backward.hpp"
#include "model/model_plans_backward.hpp"
#include "model/momentum_init_backward.hpp"
#include "model/potential_net_backward.hpp"

namespace cwm::grad {

using M = Mat<double>;
using V = Vec<double>;

struct ModelPlans : WorldModelPlans<double> {
  const ModelConfig* cfg = nullptr;
  const WorldModelParams<double>* w = nullptr;
  WorldModelPlanTapes<double> tapes;
};

ModelPlans form_plans(const ModelConfig& c, const WorldModelParams<double>& w);

struct PlanGrads : WorldModelPlanGrads<double> {
  explicit PlanGrads(const ModelPlans& P) : WorldModelPlanGrads<double>(P, *P.w) {}
};

// Adds the weight gradients implied by the plan cotangents to `out` (spectral norms differentiated
// through sigma with u, v constant).
void plans_backward(const ModelPlans& P, const PlanGrads& g, Gradients& out);

// ---- field evaluation: potential net + control (V1 field, V2 lift) at (z, a, rw) ---------------
struct FieldEval {
  M z, feats;     // z [B, D], phi(z) [B, D + D^2]
  V lz;           // lambda(z)
  PotentialTape<double> potential;
  HeadTape<double> control;   // V1
  M force, phi, control_out;  // [B, D], [B, 1], [B, D]
  M raw_kick, kick;           // force - control, and its CFL squashing (= raw when F_max = 0)
};

void field_forward(const ModelPlans& P, const M& z, const M& a, const M& rw, double F_max, FieldEval& e);

// Cotangents of a field evaluation's outputs.
struct FieldSeeds {
  M dkick, dforce, dphi;  // dkick: of the squashed kick; dforce: of the force head directly (Hodge)
  void zero(Index B, Index D) {
    dkick = M::Zero(B, D), dforce = M::Zero(B, D), dphi = M::Zero(B, 1);
  }
};

// dz += ..., drw += ... (drw may be null), plan cotangents accumulated.
void field_backward(const ModelPlans& P, const FieldEval& e, const M& a, const M& rw, double F_max,
                    const FieldSeeds& s, PlanGrads& pg, M& dz, M* drw);

// ---- curl field F(z, a) [B, D*D] --------------------------------------------------------------
struct CurlEval : HeadTape<double> {
  M F;  // antisymmetric, row-major per sample
};
void curl_forward(const ModelPlans& P, const FieldEval& at, const M& a, CurlEval& c);
// dF [B, D*D]: dz += ...
void curl_backward(const ModelPlans& P, const FieldEval& at, const M& a, const CurlEval& c, const M& dF, PlanGrads& pg,
                   M& dz);

// ---- chart predictor logits [B, K] ------------------------------------------------------------
struct ChartEval : HeadTape<double> {
  M z, feats;
  V lz;
};
void chart_forward(const ModelPlans& P, const M& z, const M& a, const M& rw, ChartEval& c);
void chart_backward(const ModelPlans& P, const ChartEval& c, const M& a, const M& rw, const M& dlogits, PlanGrads& pg,
                    M* dz, M* drw);

// ---- the critic alone: V(z) = v_out(v_critic_attn(...)) [B, 1] --------------------------------
M critic_forward(const ModelPlans& P, const M& z, const M& rw, FieldEval* keep = nullptr);
// dV [B, 1] at points z (constants): plan cotangents and drw (may be null).
void critic_backward(const ModelPlans& P, const FieldEval& e, const M& rw, const M& dV, PlanGrads& pg, M* drw);

// ---- momentum init p = lambda(z)^2 z W^T ------------------------------------------------------
M momentum_init_forward(const ModelPlans& P, const M& z);
void momentum_init_backward(const ModelPlans& P, const M& z, const M& dp, PlanGrads& pg, M* dz);

}  // namespace cwm::grad
