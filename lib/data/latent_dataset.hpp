// A Phase-2 training set: encoded latent sequences with their chart supervision (design §8,
// "Encode all frames"), as a safetensors file:
//
//   z_all          [S, T, D]  F64/F32  positions, strictly inside the unit ball
//   rw_all         [S, T, K]  F64/F32  router weights, each row a probability vector
//   K_all          [S, T]     I64      chart labels in [0, K)
//   actions        [S, T, A]  F64/F32  a_t drives the transition t -> t+1 (a_{T-1} is unused)
//   chart_centers  [K, D]     F64/F32  the atlas (bound into the model, frozen), inside the ball
//
// Reading validates everything before any training starts (shapes and mutual consistency,
// dtypes, finiteness, points inside the ball, labels in range, router rows summing to 1) and
// throws cwm::InputError with a one-line message naming the tensor and the first bad entry.
//
// Mini-batches: rollout mode uses z0 = z_all[:, 0], rw0 = rw_all[:, 0], actions a_0..a_{T-2},
// position targets z_all[:, 1..T-1] and chart targets K_all[:, 1..T-1], so the rollout's step t
// (whose chart logits come from the state before the step) is scored against frame t+1: the
// alignment of the golden loss inputs (REFERENCE.md 6), where z_targets[:, t] is compared with
// z_trajectory[:, t], the position after step t, and the same as the diffusion mode's
// CE(chart_predictor(z_t, a_t, rw_t), K_{t+1}). Diffusion mode takes the sequences as they are.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "io/safetensors.hpp"
#include "losses/diffusion.hpp"
#include "losses/phase2.hpp"
#include "model/config.hpp"

namespace cwm::data {

struct LatentDataset {
  Index S = 0, T = 0, D = 0, K = 0, A = 0;
  Mat<double> z_all;          // [S, T*D]
  Mat<double> rw_all;         // [S, T*K]
  std::vector<int> K_all;     // [S*T], (s, t) row-major
  Mat<double> actions;        // [S, T*A]
  Mat<double> chart_centers;  // [K, D]
  std::map<std::string, std::string> metadata;  // provenance (generator, options), free-form

  int label(Index s, Index t) const { return K_all[size_t(s * T + t)]; }
};

// Tolerance on |sum(rw) - 1| per row (router weights stored as F32 sum to 1 only to ~1e-7).
inline constexpr double kRouterSumTolerance = 1e-4;

LatentDataset dataset_from_file(const io::File& f, const std::string& what);
LatentDataset read_latent_dataset(const std::string& path);

// The dimensions agree with the model configuration (D, K, A); InputError otherwise.
void check_dataset_matches(const LatentDataset& ds, const ModelConfig& c, const std::string& what);
// Every invariant of the header comment (the reader calls it; generators may too).
void validate_dataset(const LatentDataset& ds, const std::string& what);

io::File dataset_to_file(const LatentDataset& ds);
void write_latent_dataset(const std::string& path, const LatentDataset& ds);

// The mini-batch of sequences `rows` in each training mode (alignment in the header comment).
Phase2Batch rollout_batch(const LatentDataset& ds, const std::vector<Index>& rows);
DiffusionBatch diffusion_batch(const LatentDataset& ds, const std::vector<Index>& rows);

}  // namespace cwm::data
