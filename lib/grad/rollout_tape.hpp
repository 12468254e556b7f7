// The world model's rollout (model/rollout.hpp) taped, and its reverse pass: per horizon step
// the chart logits, the conditional jump and the N-step segment. Jumps are argmax decisions
// (the Boltzmann logits carry no gradient); gradients flow through softmax(chart_logits) into
// the chart weights of every later evaluation, and through the selected branch: a jumper's
// position project_to_ball(c_target) and its fresh momentum momentum_init(that position).
#pragma once
#include <vector>

#include "grad/segment_tape.hpp"
#include "model/rollout.hpp"

namespace cwm::grad {

struct HorizonRecord {
  M a, rw_in;         // the step's action and the chart weights it starts with
  M z_in, p_in;       // the state it starts with (before the jump)
  ChartEval chart;    // chart_predictor(z_in, a, rw_in)
  std::vector<Index> jump_target;  // per sample: the target chart of a jumper, -1 otherwise
  M z_jump;           // [B, D] project_to_ball(c_target) on jumper rows
  M rw;               // the chart weights of the segment: softmax(logits) with jumps, rw_in without
  Segment seg;
};

struct RolloutTape {
  M z0, p0;
  std::vector<HorizonRecord> steps;
  RolloutOutput<double> out;  // exactly what rollout() returns
};

// With the step constants k (step_constants(StepParams)); the first form uses the model's
// reference step, step_constants(reference_step_params(m)).
RolloutTape rollout_forward(const WorldModel<double>& m, const ModelPlans& P, const M& z0, const M& actions, const M& rw0,
                            NoiseSource<double>& noise, const StepConstants& k);
RolloutTape rollout_forward(const WorldModel<double>& m, const ModelPlans& P, const M& z0, const M& actions, const M& rw0,
                            NoiseSource<double>& noise);

// sum over horizon steps, R sub-steps and samples of ||T||_F^2 (loss_terms/curl_size.hpp); 0 with the
// rotation off.
double curl_size_sum(const RolloutTape& tape, const StepConstants& k);

// Cotangents of the rollout's outputs (empty matrices: none). Layouts as RolloutOutput.
struct RolloutSeeds {
  M dz_trajectory, dmomenta;  // [B, H*D]
  M dchart_logits;            // [B, H*K]
  M dphi_eff;                 // [B, H]
  M dharmonic;                // [B, H*D] (hodge_harmonic_forces)
  M denergy;                  // [B, H*N] (the per-sub-step energies)
  M drouter_weights_final;    // [B, K]
  double dcurl_size = 0;      // of curl_size_sum(tape, k)
};

void rollout_backward(const ModelPlans& P, const StepConstants& k, const RolloutTape& tape, const RolloutSeeds& seeds,
                      PlanGrads& pg);

// softmax over rows: dx += J^T dy at y = softmax(x).
void softmax_rows_backward(const M& y, const M& dy, M& dx);

}  // namespace cwm::grad
