// Adam over the world model's trainable weights, with the design's parameter groups (§8) and
// gradient-norm clipping.
//
// Groups: every trainable tensor is in the base group at the learning rate lr, except the chart
// centers (`*.chart_tok.chart_centers`), which move at chart_center_lr_scale * lr (0.1: "centers
// should move slowly for atlas stability"). After bind_chart_centers the centers are the atlas's
// and are frozen (freeze_chart_centers()): no update, no moment state change, and, as for a
// tensor without a gradient in the reference, they do not count in the clipped norm.
//
// One step, as torch.nn.utils.clip_grad_norm_ followed by torch.optim.Adam:
//   n = sqrt(sum over unfrozen tensors of |g|^2);  g *= min(1, max_norm / (n + 1e-6))  (max_norm > 0)
//   m = b1 m + (1 - b1) g;  v = b2 v + (1 - b2) g^2
//   w -= (lr_group / (1 - b1^t)) m / (sqrt(v) / sqrt(1 - b2^t) + eps)
// Everything is a deterministic function of the weights, gradients and state; the state (step
// count, m, v, the frozen flag) round-trips through a safetensors file bit for bit.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "grad/gradients.hpp"
#include "io/safetensors.hpp"
#include "model/config.hpp"
#include "model/params.hpp"

namespace cwm::train {

struct AdamOptions {
  double lr = 1e-3;
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  double chart_center_lr_scale = 0.1;
  double max_grad_norm = 1.0;  // 0: no clipping
};

enum class ParamGroup { Base, ChartCenters };
ParamGroup param_group_of(const std::string& name);
const char* param_group_name(ParamGroup g);

// What one step did.
struct StepReport {
  double grad_norm = 0;   // before clipping, over the unfrozen tensors
  double clip_scale = 1;  // factor applied to the gradients (1: not clipped)
};

class Adam {
 public:
  Adam(const ModelConfig& c, const WorldModelParams<double>& like, AdamOptions options);

  const AdamOptions& options() const { return o_; }
  void freeze_chart_centers(bool frozen = true) { centers_frozen_ = frozen; }
  bool chart_centers_frozen() const { return centers_frozen_; }
  int64_t steps() const { return t_; }
  double group_lr(ParamGroup g) const { return g == ParamGroup::ChartCenters ? o_.lr * o_.chart_center_lr_scale : o_.lr; }

  // Clips `g` in place and updates `w` (same configuration as the constructor's). Non-finite
  // gradients throw std::runtime_error before anything is changed.
  StepReport step(WorldModelParams<double>& w, Gradients& g);

  // The state as tensors "<prefix>exp_avg.<weight>", "<prefix>exp_avg_sq.<weight>" and the
  // metadata entry "<prefix>state" (JSON: step, options, frozen flag).
  void save(io::File& f, const std::string& prefix = "adam.") const;
  // Restores a saved state; InputError if it does not match this model's tensors or options.
  void load(const io::File& f, const std::string& prefix = "adam.");

 private:
  ModelConfig cfg_;
  AdamOptions o_;
  bool centers_frozen_ = false;
  int64_t t_ = 0;
  std::vector<std::string> names_;
  std::vector<ParamGroup> groups_;
  std::vector<std::vector<int64_t>> shapes_;
  std::vector<Mat<double>> m_, v_;
};

}  // namespace cwm::train
