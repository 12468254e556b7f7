// The design's instruments (§9) of a world model on a batch of sequences, from one forward
// rollout with jumps off (Phase 2): how far the rollout lands from the data, whether the chart
// predictor picks the next chart, how well energy is conserved, how the force splits (Hodge
// ratios) and how large the momenta are. The trainer evaluates them after every epoch on a fixed
// subset with a fixed noise seed, so that epochs are comparable.
#pragma once
#include <string>
#include <vector>

#include "random/noise.hpp"
#include "losses/phase2.hpp"
#include "model/rollout.hpp"
#include "model/world_model.hpp"

namespace cwm::train {

struct Instruments {
  double geodesic = 0;        // mean d(z_pred, z_target) over B x H
  double geo_miss = 0;        // mean d at the last horizon step
  double chart_accuracy = 0;  // fraction of (b, t) where argmax chart_logits = the target chart
  double energy_var = 0;      // the rollout's sub-step energy variance
  double hodge_cons = 0, hodge_sol = 0, hodge_harm = 0;  // mean Hodge ratios over B x H
  double mean_momentum = 0;   // mean |p| over B x H

  // (name, value) in CSV column order.
  std::vector<std::pair<std::string, double>> named() const;
};

// The instruments of a rollout `o` of `batch` by a model with configuration `c`.
Instruments instruments_of(const RolloutOutput<double>& o, const Phase2Batch& batch, const ModelConfig& c);

// One forward rollout and its instruments. The rollout runs the model's reference step with the R
// sub-step's variant `rotation` (the variant the model is trained with, train/trainer.hpp).
Instruments evaluate_instruments(const WorldModel<double>& m, const Phase2Batch& batch, NoiseSource<double>& noise,
                                 RotationVariant rotation = RotationVariant::BorisReference);

}  // namespace cwm::train
