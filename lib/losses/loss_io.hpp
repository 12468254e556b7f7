// Loss inputs and outputs as safetensors, under the golden files' names: a golden
// *.io.safetensors holds the Phase-2 batch (input.z0, input.actions, input.rw0,
// loss.input.{z_targets, chart_targets, noise, pde_probes, pde_perm}) and the diffusion sequence
// (loss.input.{z_targets, rw_all, K_all} with input.actions). Outputs are loss.phase2.<term>,
// loss.diffusion.<term>, grad.phase2.<param>, grad.diffusion.<param>.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "io/safetensors.hpp"
#include "losses/diffusion.hpp"
#include "losses/phase2.hpp"

namespace cwm {

struct LossInputs {
  Phase2Batch phase2;
  std::optional<std::vector<double>> phase2_noise;  // loss.input.noise [H, N, B, D], flattened
  DiffusionBatch diffusion;
  std::optional<LossConfig> loss_config;  // __metadata__.loss_config, when present
};

// Reads and validates every tensor above (InputError with a one-line message naming the tensor).
LossInputs read_loss_inputs(const io::File& f, const ModelConfig& c, const std::string& what);

// The outputs; gradients are written when non-null.
io::File loss_outputs(const ModelConfig& c, const LossResult& phase2, const LossResult& diffusion,
                      const Gradients* grad_phase2, const Gradients* grad_diffusion);

}  // namespace cwm
