// The pieces of the Phase-2 loss and its reverse pass that act on a whole batch's rollout
// outputs: the terms, the total, the outputs' cotangents, and the screened-Poisson stencil and
// residual. phase2_loss_and_grad (one taped rollout of the batch) and
// phase2_loss_and_grad_per_sample (one taped rollout per sample, outputs gathered) both call
// these on the batch's outputs, so the two reductions share every formula of the loss.
#pragma once
#include <vector>

#include "grad/rollout_tape.hpp"
#include "losses/loss_config.hpp"
#include "losses/loss_result.hpp"
#include "losses/phase2.hpp"

namespace cwm::phase2 {

// Whether the screened-Poisson chart weights (V1: the batch mean of router_weights_final; V2: each
// point's own sample's row) carry gradient back into the rollout. The reference detaches only the points: with rw* detached the
// golden gradients of the jump cases are missed by up to 5e-3.
inline constexpr bool kPoissonRouterWeightsCarryGradient = true;

// geodesic, chart_transition, momentum_reg, energy_conservation (o.energy_var) and hodge.
void rollout_terms(const RolloutOutput<double>& o, const Phase2Batch& batch, Index D, Index K, LossResult& L);

// samples x horizon steps x R sub-steps: the curl-size penalty's mean is over these.
double curl_size_count(const RolloutOutput<double>& o, Index N);

// total from the terms (screened_poisson included); with the curl-size penalty on, also the
// curl_size term from curl_sum = curl_size_sum over the batch.
void add_total(const LossConfig& cfg, double curl_sum, double curl_count, LossResult& L);

// The cotangents of the outputs from every term but the screened Poisson one
// (drouter_weights_final is left empty: it comes from the critic's reverse pass).
grad::RolloutSeeds rollout_term_seeds(const RolloutOutput<double>& o, const Phase2Batch& batch, const LossConfig& cfg,
                                      Index D, Index K, Index N, double curl_count);

// The screened-Poisson sample of a batch's outputs and the critic's stencil on it: stencil rows
// in (2n + 3) blocks of Mp rows, each block the points in sample order; rw_rep the chart weights
// of every stencil row.
struct PoissonStencil {
  PoissonSample<double> sample;
  Mat<double> stencil, rw_rep;
  Index n_probes = 0, Mp = 0;
};
PoissonStencil poisson_stencil(const RolloutOutput<double>& o, const Phase2Batch& batch, const ModelConfig& c,
                               NoiseSource<double>& noise);

// The screened_poisson term from the critic's values V_all at the stencil; with dV_all non-null
// also its cotangent d(w_screened_poisson screened_poisson) / dV_all.
double screened_poisson_term(const PoissonStencil& s, const Vec<double>& V_all, const LossConfig& cfg, Vec<double>* dV_all);

}  // namespace cwm::phase2
