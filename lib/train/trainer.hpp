// Phase-2 training of the world model (design §8, issue 5 item 5).
//
// Setup: the data set's chart centers are bound into the model (bind_chart_centers) and frozen;
// jumps are off (the training model runs with use_jump = false; the weights are saved with the
// configuration they were given). Every epoch visits the sequences in a Philox permutation of
// (seed, epoch), in mini-batches of `batch` (the last may be shorter); each mini-batch is one
// loss evaluation with its reverse-mode gradient, with spectral normalisation in training mode
// (power-iteration vectors written back), one gradient-norm clip and one Adam step.
//   rollout mode:   phase2_loss_and_grad on data::rollout_batch (alignment in data/latent_dataset.hpp),
//                   thermostat and Poisson-probe draws from PhiloxNoise(seed), counter carried
//                   across batches, epochs and checkpoints;
//   diffusion mode: diffusion_loss_and_grad on data::diffusion_batch (deterministic).
// After every epoch: the instruments (train/instruments.hpp) on the first eval_sequences
// sequences with PhiloxNoise(seed ^ kEvalNoiseKey) restarted each time; a checkpoint; one CSV
// row; one printed line. With eval_every > 0 the evaluation log (train/eval_log.hpp) measures the
// same subset with the same noise every eval_every optimiser steps, without changing the run. A fresh run also evaluates and logs the instruments of its initial model
// (centers bound) as epoch 0, the reference point of the run. A non-finite loss or gradient
// stops the run with an error before the step is applied (the last checkpoint stays valid).
//
// `rotation` is the R sub-step's variant of the rollout mode's rollouts, the training loss's and
// the instruments' alike: boris-reference (the reference's) or cayley or exp
// (grad::trainable_rotation_variants()). The run's identity (checkpoints) records it when it is
// not the reference's, as it records the loss weights (among them the optional w_curl_size).
//
// `reduction` per-sample (rollout mode) reduces each mini-batch's gradient with a fixed unit
// (a sample, a Poisson point) and a fixed order, so a run on any number of ranks (`shard`, each
// taking its block of every mini-batch) gives the same weights, bit for bit, as the single
// process with the same reduction; the identity records it when it is not batched (the rank
// count is not part of it: a run may resume on another number of ranks).
#pragma once
#include <cstdint>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "data/latent_dataset.hpp"
#include "losses/loss_config.hpp"
#include "losses/phase2_per_sample.hpp"
#include "model/config.hpp"
#include "model/params.hpp"
#include "train/adam.hpp"
#include "train/instruments.hpp"
#include "train/training_log.hpp"

namespace cwm::train {

inline constexpr std::uint64_t kEvalNoiseKey = 0x6576616c75617465ull;  // "evaluate"

enum class TrainMode { Rollout, Diffusion };
TrainMode parse_train_mode(const std::string& s);
const char* train_mode_name(TrainMode m);

struct TrainOptions {
  TrainMode mode = TrainMode::Rollout;
  int epochs = 1;              // total epochs of the run (a resumed run continues up to this)
  Index batch = 32;
  std::uint64_t seed = 0;
  AdamOptions adam;
  LossConfig loss;
  RotationVariant rotation = RotationVariant::BorisReference;  // rollout mode only
  // How the gradient of a mini-batch is reduced (rollout mode): batched, the default and every
  // shipped result's, or per-sample (losses/phase2_per_sample.hpp), whose weights are the same
  // bits for every shard below.
  GradientReduction reduction = GradientReduction::Batched;
  // This process's share of every mini-batch (data-parallel training, e.g. one MPI rank): more
  // than one rank needs the per-sample reduction. Every rank computes the same weights; only
  // rank 0 writes the checkpoints, the logs and `out`.
  Shard shard;
  Index eval_sequences = 256;  // size of the instrument subset (the first sequences)
  std::string checkpoint_path; // "" : no checkpoints
  std::string log_path;        // "" : no CSV
  int eval_every = 0;          // > 0: the evaluation log every eval_every optimiser steps (rollout mode)
  std::string eval_log_path;   // its file (required with eval_every)
  LogProvenance eval_log_provenance;  // `# key: value` lines it adds to the trainer's (toolkit version, config)
  bool progress = false;       // draw a progress bar on stderr
};

struct EpochRecord {
  int epoch = 0;
  double seconds = 0;
  int64_t steps = 0;              // optimiser steps so far
  double grad_norm = 0;           // mean pre-clip gradient norm over the epoch's steps
  double clipped_fraction = 0;    // fraction of steps whose gradient was clipped
  std::map<std::string, double> train;  // every loss term, mean over the epoch weighted by batch size
  Instruments eval;
};

struct TrainResult {
  WorldModelParams<double> params;  // the final weights
  std::vector<EpochRecord> epochs;  // the epochs this call ran
  std::optional<Instruments> initial;  // epoch 0 (fresh runs only): the initial model's instruments
};

// A fresh run from `init` (random or --init weights).
TrainResult train_world_model(const ModelConfig& c, WorldModelParams<double> init, const data::LatentDataset& ds,
                              const TrainOptions& o, std::ostream* out);

// Continues the run saved in `checkpoint` up to o.epochs; the configuration, data and every
// option but the epoch count must equal the checkpoint's (InputError naming the difference).
TrainResult resume_training(const std::string& checkpoint, const ModelConfig& c, const data::LatentDataset& ds,
                            const TrainOptions& o, std::ostream* out);

// The CSV columns of a mode: epoch, seconds, steps, lr, grad_norm, clipped_fraction,
// train_<term>..., eval_<instrument>... The second form adds train_curl_size when the options'
// loss has the curl-size penalty on.
std::vector<std::string> log_columns(TrainMode mode);
std::vector<std::string> log_columns(const TrainOptions& o);

}  // namespace cwm::train
