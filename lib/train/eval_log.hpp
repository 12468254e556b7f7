// The evaluation log of a training run (`cwm train --eval-every N --eval-log FILE`, issue 14):
// the model measured on the trainer's fixed evaluation subset (the first eval_sequences
// sequences) with the fixed evaluation noise (PhiloxNoise(seed ^ kEvalNoiseKey), restarted for
// every row), at step 0 (the initial model, centers bound), after every N-th optimiser step and
// after the run's last step. Columns:
//   step, epoch (steps / steps per epoch, fractional),
//   eval_<term>   every term of the run's loss (train/trainer.hpp's per-epoch log has them as train_<term>),
//   eval_<name>   the rollout instruments (train/instruments.hpp) whose name is not a loss term (the
//                 instrument `geodesic` is the loss term `geodesic`: the mean distance over B x H of
//                 the same rollout with the same draws, so it is written once),
//   curl_...      the curl instruments (train/curl_instruments.hpp) of the same rollout,
// under `# key: value` provenance lines that name the run (its identity, N, the noise, and what
// the caller adds, such as the toolkit version and the model configuration).
//
// Measuring changes nothing in training: the model is read through a const reference, spectral
// normalisation runs in evaluation mode (no power-iteration write-back), and the noise is its own
// generator. A resumed run keeps the rows its checkpoint covers that an uninterrupted run also
// has (steps on the N grid up to the checkpoint's step) and drops the rest, so the finished log
// equals an uninterrupted run's.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "integrators/schemes/stepper.hpp"
#include "losses/loss_config.hpp"
#include "losses/phase2.hpp"
#include "model/world_model.hpp"
#include "train/training_log.hpp"

namespace cwm::train {

struct EvalLogSettings {
  int every = 0;                  // N: the optimiser steps between rows
  std::string path;
  std::uint64_t seed = 0;         // the run's seed (the noise is PhiloxNoise(seed ^ kEvalNoiseKey))
  LossConfig loss;
  std::vector<std::string> terms; // the loss terms, in column order
  RotationVariant rotation = RotationVariant::BorisReference;  // the run's R sub-step (train/trainer.hpp)
  long steps_per_epoch = 1;
  LogProvenance provenance;       // every `# key: value` line
};

class EvalLog {
 public:
  // A fresh log (steps_done == 0) or the continuation of the first part's log.
  EvalLog(EvalLogSettings settings, long steps_done);
  // Records the row of `step` when it is on the N grid.
  void after_step(long step, const WorldModel<double>& m, const Phase2Batch& batch);
  // Step 0 (fresh runs) or the run's last step, unless already recorded.
  void record_unless_done(long step, const WorldModel<double>& m, const Phase2Batch& batch);
  // Removes a log this run created (when the run fails before its first step).
  void discard_if_fresh();

 private:
  void record(long step, const WorldModel<double>& m, const Phase2Batch& batch);
  EvalLogSettings s_;
  std::optional<TrainingLog> log_;
  long last_ = -1;  // the last step recorded
  bool fresh_ = false;
};

// The columns of an evaluation log of a run with these loss terms.
std::vector<std::string> eval_log_columns(const std::vector<std::string>& terms);

}  // namespace cwm::train
