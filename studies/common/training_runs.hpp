// The training sweep of the learned_curl study as files (written by scripts/train-learned-curl.sh):
// <runs>/manifest.csv, one row per run (run, config, d_model, rotation, temperature, w_curl, seed,
// epochs, steps, eval_every, weights), and per run <run>.eval.csv, the evaluation log of
// `cwm train --eval-every` (step, epoch, eval_<loss term>..., eval_<instrument>..., curl_...), and
// <run>.train.csv, the per-epoch log. Reading checks everything before a study computes anything:
// a missing file, a missing column, a non-number or steps that do not increase is one InputError
// naming the file.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "common/csv.hpp"

namespace cwm::study {

struct TrainingRun {
  std::string run, config, rotation;
  int d_model = 0, seed = 0, epochs = 0;
  double temperature = 0, w_curl = 0;
  long steps = 0, eval_every = 0;
  std::string weights;  // relative to the source tree; "" when the run's weights are not shipped
  CsvTable eval;        // <run>.eval.csv
  CsvTable train;       // <run>.train.csv
};

// Every run of `runs_dir`/manifest.csv in manifest order, with its logs. `eval_columns`: columns
// each eval log must have (besides step and epoch, which it always must).
std::vector<TrainingRun> read_training_runs(const std::filesystem::path& runs_dir,
                                            const std::vector<std::string>& eval_columns);

// The configs of `runs` in first-appearance order.
std::vector<std::string> run_configs(const std::vector<TrainingRun>& runs);

// The row of `run`'s eval log at `step` exactly; InputError when there is none.
size_t eval_row_at(const TrainingRun& run, long step);

}  // namespace cwm::study
