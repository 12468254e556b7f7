// The Phase-2 loss and gradient with a reduction whose unit is fixed: the shard-invariant
// gradient of data-parallel training (issue 17 part 3).
//
// phase2_loss_and_grad (the batched reduction, the default) runs the batch as one taped rollout;
// its weight gradients are matrix products summed over the batch rows inside the backward
// kernels, so any split of the batch changes the order of the sums and the last bits. The
// per-sample reduction instead
//   - runs each sample b as its own B = 1 taped rollout, drawing exactly the rows b of the
//     batch's Philox draws (the stream is counter-based per row), and gathers the outputs in
//     batch order, so every rank holds the batch's outputs;
//   - computes the loss and the outputs' cotangents on them (losses/phase2_parts.hpp), the same
//     on every rank; the screened-Poisson sample draws from the stream after the rollout's
//     draws, as in the batched reduction;
//   - evaluates the critic on the stencil one Poisson point at a time (its 2n + 3 stencil rows);
//   - gives one weight-gradient vector per Poisson point (critic reverse pass) and one per sample
//     (rollout reverse pass with that sample's cotangent rows), gathers them and adds them in a
//     fixed order: points 0 .. Mp-1, then samples 0 .. B-1.
// Each unit's arithmetic is the same whichever rank runs it and the sum's order is fixed, so the
// loss and the gradient are bit-identical for every shard size, the single process included.
// They equal the batched reduction's to rounding (not bit for bit: B = 1 products sum in another
// order). The cost: B rollouts of one row instead of one of B rows, and (B + Mp) gradient vectors
// gathered per step.
#pragma once
#include <cstdint>
#include <string>

#include "losses/phase2.hpp"
#include "losses/shard.hpp"

namespace cwm {

enum class GradientReduction { Batched, PerSample };
GradientReduction parse_gradient_reduction(const std::string& s);  // "batched", "per-sample"
const char* gradient_reduction_name(GradientReduction r);

// A PhiloxNoise stream by its key and next draw number (PhiloxNoise(seed, call)).
struct PhiloxStream {
  std::uint64_t seed = 0;
  std::uint64_t call = 0;
};

// The loss and, when `grad` is non-null, its gradient (overwritten) by the per-sample
// reduction; every rank of `shard` returns the same bits. The draws come from `noise`, whose call
// counter is advanced past them as PhiloxNoise's would be by phase2_loss_and_grad. Eval-mode
// spectral normalisation.
LossResult phase2_loss_and_grad_per_sample(const WorldModel<double>& m, const Phase2Batch& batch, const LossConfig& cfg,
                                           PhiloxStream& noise, Gradients* grad, RotationVariant rotation,
                                           const Shard& shard = {});

// Same; with SpectralMode::Train the power-iteration vectors are written back afterwards.
LossResult phase2_loss_and_grad_per_sample(WorldModel<double>& m, const Phase2Batch& batch, const LossConfig& cfg,
                                           PhiloxStream& noise, Gradients* grad, SpectralMode mode,
                                           RotationVariant rotation, const Shard& shard = {});

}  // namespace cwm
