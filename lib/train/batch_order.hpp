// The order in which a training epoch visits the sequences: a Fisher-Yates shuffle driven by
// counter-based Philox draws keyed by the training seed, one permutation per epoch. It is a pure
// function of (seed, epoch, n), so a resumed run visits exactly the batches the uninterrupted run
// would have, with no generator state to checkpoint.
#pragma once
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

#include "core/types.hpp"
#include "random/philox.hpp"

namespace cwm::train {

inline constexpr std::uint32_t kPermutationStream = 0x7065726d;  // "perm"

inline std::vector<Index> epoch_permutation(std::uint64_t seed, std::uint64_t epoch, Index n) {
  std::vector<Index> p(static_cast<size_t>(n));
  std::iota(p.begin(), p.end(), Index(0));
  for (Index i = n - 1; i > 0; --i) {
    // j uniform in [0, i]; the 53-bit uniform makes the modulo bias irrelevant (< 2^-30 for any
    // realistic n).
    Index j = Index(data::philox_unit(seed, kPermutationStream, std::uint64_t(i), std::uint32_t(epoch)) * double(i + 1));
    if (j > i) j = i;
    std::swap(p[size_t(i)], p[size_t(j)]);
  }
  return p;
}

// Consecutive mini-batches of at most `batch` entries of the permutation (the last may be shorter,
// as a data loader without drop_last).
inline std::vector<std::vector<Index>> mini_batches(const std::vector<Index>& order, Index batch) {
  std::vector<std::vector<Index>> out;
  for (size_t i = 0; i < order.size(); i += size_t(batch))
    out.emplace_back(order.begin() + long(i), order.begin() + long(std::min(order.size(), i + size_t(batch))));
  return out;
}

}  // namespace cwm::train
