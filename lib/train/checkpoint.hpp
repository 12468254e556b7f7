// Training checkpoints: everything a run needs to continue exactly, in one safetensors file
// written atomically (a crash leaves the previous checkpoint intact):
//   - the model's state dict under the PyTorch names, with __metadata__.config, _u buffers
//     included;
//   - the Adam state (train/adam.hpp) under the prefix "adam." (the weights readers reject
//     tensors they do not know, so a checkpoint is not itself a weights file: the trainer writes
//     the final weights separately);
//   - __metadata__.train_state: epochs done, the thermostat noise counter, and the run's identity
//     (mode, batch size, seed, loss weights, evaluation subset, data fingerprint) that a resumed
//     run must share for its continuation to be exact.
// The batch order needs no state: it is a pure function of (seed, epoch).
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "data/latent_dataset.hpp"
#include "io/safetensors.hpp"
#include "model/params.hpp"
#include "train/adam.hpp"

namespace cwm::train {

inline constexpr const char* kOptimizerPrefix = "adam.";

struct TrainState {
  int epochs_done = 0;
  std::uint64_t noise_calls = 0;  // PhiloxNoise calls consumed by the training rollouts
  nlohmann::json run;             // the run's identity (see above)
};

void save_checkpoint(const std::string& path, WorldModelParams<double>& w, const ModelConfig& c, const Adam& adam,
                     const TrainState& s);

struct Checkpoint {
  ModelConfig config;
  WorldModelParams<double> params;
  TrainState state;
  io::File file;  // for Adam::load
};

Checkpoint load_checkpoint(const std::string& path);

// FNV-1a over the data set's values (exact bit patterns) and shapes: "the same data".
std::string dataset_fingerprint(const data::LatentDataset& ds);

}  // namespace cwm::train
