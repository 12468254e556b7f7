// block_range: the split of items over ranks is a partition of [0, n) into contiguous blocks in
// rank order, the first n % size one longer; and the single-process communicator gathers what
// it is given (without a Session, rank 0 of 1 in either build).
#include <gtest/gtest.h>

#include <cstddef>
#include <vector>

#include "core/types.hpp"
#include "distributed/communicator.hpp"

namespace {

using cwm::dist::block_range;

TEST(BlockRange, PartitionsInRankOrderWithTheLongerBlocksFirst) {
  for (std::size_t n : {0u, 1u, 2u, 3u, 7u, 10u, 576u}) {
    for (int size : {1, 2, 3, 4, 8, 13}) {
      std::size_t expected_begin = 0;
      for (int r = 0; r < size; ++r) {
        const auto [begin, end] = block_range(n, r, size);
        EXPECT_EQ(begin, expected_begin) << "n=" << n << " size=" << size << " rank=" << r;
        const std::size_t want = n / size + (static_cast<std::size_t>(r) < n % size ? 1 : 0);
        EXPECT_EQ(end - begin, want) << "n=" << n << " size=" << size << " rank=" << r;
        expected_begin = end;
      }
      EXPECT_EQ(expected_begin, n) << "n=" << n << " size=" << size;
    }
  }
}

TEST(BlockRange, ExplicitSplitOfTenOverThree) {
  EXPECT_EQ(block_range(10, 0, 3), std::make_pair(std::size_t{0}, std::size_t{4}));
  EXPECT_EQ(block_range(10, 1, 3), std::make_pair(std::size_t{4}, std::size_t{7}));
  EXPECT_EQ(block_range(10, 2, 3), std::make_pair(std::size_t{7}, std::size_t{10}));
}

TEST(BlockRange, RejectsABadRankOrSize) {
  EXPECT_THROW(block_range(5, 0, 0), cwm::InputError);
  EXPECT_THROW(block_range(5, -1, 2), cwm::InputError);
  EXPECT_THROW(block_range(5, 2, 2), cwm::InputError);
}

TEST(Communicator, OneProcessIsRankZeroOfOneAndGathersItsOwnPart) {
  EXPECT_EQ(cwm::dist::rank(), 0);
  EXPECT_EQ(cwm::dist::size(), 1);
  EXPECT_TRUE(cwm::dist::is_root());
  const std::vector<double> mine{1.5, -2.0, 3.25};
  EXPECT_EQ(cwm::dist::allgather(mine), mine);
  const std::vector<std::byte> bytes{std::byte{1}, std::byte{255}};
  EXPECT_EQ(cwm::dist::allgather_bytes(bytes), bytes);
  EXPECT_TRUE(cwm::dist::allgather(std::vector<double>{}).empty());
}

}  // namespace
