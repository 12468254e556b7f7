// parallel_for over MPI ranks: rank r computes its block of the items (block_range; threads
// within the rank as parallel_for), then every item's result slots travel to every rank in item
// order (codec.hpp, one allgather), so after the call all ranks hold the same bytes as one
// process would have computed, and the code after the sweep runs unchanged on each. Items must
// already be independent of who computes them (seeded by item index, derive_seed); with one rank
// this is parallel_for.
#pragma once
#include <cstddef>
#include <utility>
#include <vector>

#include "common/codec.hpp"
#include "common/parallel.hpp"
#include "distributed/communicator.hpp"

namespace cwm::study {

// Calls f(i) for this rank's items of [0, n), then gathers. `slots(i)` returns item i's outputs
// as a tuple of references (e.g. [&](size_t i) { return std::tie(results[i], times[i]); }): what
// f(i) writes and nothing else.
template <class F, class Slots>
void distributed_for(std::size_t n, int threads, F&& f, Slots&& slots) {
  const int ranks = dist::size();
  if (ranks == 1) {
    parallel_for(n, threads, f);
    return;
  }
  const auto [begin, end] = dist::block_range(n, dist::rank(), ranks);
  parallel_for(end - begin, threads, [&](std::size_t k) { f(begin + k); });
  codec::Writer mine;
  for (std::size_t i = begin; i < end; ++i) codec::encode(mine, slots(i));
  const std::vector<std::byte> all = dist::allgather_bytes(mine.bytes());
  // Blocks are in rank order, so the gathered bytes are the items in order 0..n-1.
  codec::Reader reader(all);
  for (std::size_t i = 0; i < n; ++i) {
    auto out = slots(i);
    codec::decode(reader, out);
  }
  if (!reader.done()) throw InputError("distributed_for: the gathered results have bytes left over");
}

}  // namespace cwm::study
