// The epoch permutation (train/batch_order.hpp): a permutation, a pure function of (seed, epoch),
// different across epochs and seeds, and without a visible bias.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "train/batch_order.hpp"

namespace cwm::test {
namespace {

TEST(BatchOrder, IsAPermutationAndDeterministic) {
  for (Index n : {1, 2, 7, 100, 1000}) {
    const auto p = train::epoch_permutation(42, 3, n);
    std::vector<Index> sorted = p;
    std::sort(sorted.begin(), sorted.end());
    for (Index i = 0; i < n; ++i) EXPECT_EQ(sorted[size_t(i)], i);
    EXPECT_EQ(p, train::epoch_permutation(42, 3, n));
  }
}

TEST(BatchOrder, DiffersAcrossEpochsAndSeeds) {
  const auto a = train::epoch_permutation(1, 1, 64);
  EXPECT_NE(a, train::epoch_permutation(1, 2, 64));
  EXPECT_NE(a, train::epoch_permutation(2, 1, 64));
  std::set<std::vector<Index>> seen;
  for (std::uint64_t e = 1; e <= 50; ++e) seen.insert(train::epoch_permutation(9, e, 8));
  EXPECT_GT(seen.size(), 45u);  // 8! = 40320 orders: collisions are rare
}

TEST(BatchOrder, EveryPositionIsEquallyLikely) {
  // Over many epochs element 0 lands in each of n slots about equally often.
  const Index n = 5;
  const int epochs = 20000;
  std::vector<int> count(size_t(n), 0);
  for (int e = 0; e < epochs; ++e) {
    const auto p = train::epoch_permutation(7, std::uint64_t(e), n);
    count[size_t(std::find(p.begin(), p.end(), Index(0)) - p.begin())]++;
  }
  for (int k : count) EXPECT_NEAR(double(k) / epochs, 1.0 / double(n), 0.015);
}

TEST(BatchOrder, MiniBatchesCoverTheOrderInSequence) {
  const auto p = train::epoch_permutation(3, 1, 10);
  const auto b = train::mini_batches(p, 4);
  ASSERT_EQ(b.size(), 3u);
  EXPECT_EQ(b[0].size(), 4u);
  EXPECT_EQ(b[2].size(), 2u);
  std::vector<Index> joined;
  for (const auto& x : b) joined.insert(joined.end(), x.begin(), x.end());
  EXPECT_EQ(joined, p);
  EXPECT_EQ(train::mini_batches(p, 100).size(), 1u);
}

}  // namespace
}  // namespace cwm::test
