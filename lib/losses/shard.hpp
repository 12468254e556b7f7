// One rank's share of a data-parallel loss evaluation, and the exchange that joins the shares.
//
// The per-sample reduction (losses/phase2_per_sample.hpp) is written against this and not
// against MPI, so it runs (and is tested) with any exchange: the single process (the default,
// allgather = the identity), threads with an in-process exchange, or MPI ranks
// (lib/distributed). `allgather` must return every rank's span concatenated in rank order,
// the spans of different ranks may differ in length.
#pragma once
#include <cstddef>
#include <functional>
#include <span>
#include <utility>
#include <vector>

namespace cwm {

struct Shard {
  int rank = 0, size = 1;
  std::function<std::vector<double>(std::span<const double>)> allgather = [](std::span<const double> mine) {
    return std::vector<double>(mine.begin(), mine.end());
  };

  // The items [first, last) of n that `rank` owns: contiguous blocks in rank order, the first
  // n % size ranks one item more (the split of dist::block_range).
  static std::pair<std::size_t, std::size_t> block(std::size_t n, int rank, int size) {
    const std::size_t r = std::size_t(rank), s = std::size_t(size), q = n / s, extra = n % s;
    const std::size_t first = r * q + std::min(r, extra);
    return {first, first + q + (r < extra ? 1 : 0)};
  }
  std::pair<std::size_t, std::size_t> block(std::size_t n) const { return block(n, rank, size); }
};

}  // namespace cwm
