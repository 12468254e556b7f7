// block_range: the one split of items over ranks, the same in both builds.
#include "distributed/communicator.hpp"

#include <algorithm>
#include <string>

#include "core/types.hpp"

namespace cwm::dist {

std::pair<std::size_t, std::size_t> block_range(std::size_t n, int rank, int size) {
  if (size < 1) throw InputError("block_range: the rank count must be at least 1, got " + std::to_string(size));
  if (rank < 0 || rank >= size)
    throw InputError("block_range: rank " + std::to_string(rank) + " is not in [0, " + std::to_string(size) + ")");
  const auto r = static_cast<std::size_t>(rank);
  const auto s = static_cast<std::size_t>(size);
  const std::size_t base = n / s, longer = n % s;
  // Ranks below `longer` own base + 1 items, the others base.
  const std::size_t begin = r * base + std::min(r, longer);
  return {begin, begin + base + (r < longer ? 1 : 0)};
}

}  // namespace cwm::dist
