// The sweep-result codec (studies/common/codec.hpp): every supported shape round-trips bit for
// bit, and truncated or mismatched bytes are a cwm::InputError, never a read past the end.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "common/codec.hpp"
#include "common/distributed_for.hpp"
#include "core/types.hpp"

namespace {

using namespace cwm::study;

enum class Colour : int { Red = 1, Blue = 7 };

struct Pod {  // trivially copyable: encoded as its bytes
  int a;
  double b;
};

struct Inner {
  std::string name;
  std::vector<double> values;
  CWM_CODEC_FIELDS(name, values)
};

struct Outer {
  int id = 0;
  Colour colour = Colour::Red;
  std::vector<Inner> inners;
  std::map<std::pair<int, std::string>, double> table;
  std::array<Pod, 2> pods{};
  std::optional<long> maybe, none;
  std::vector<bool> flags;
  cwm::Mat<double> matrix;
  std::tuple<float, std::string> pair_like;
  CWM_CODEC_FIELDS(id, colour, inners, table, pods, maybe, none, flags, matrix, pair_like)
};

bool same_bits(double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; }

Outer sample() {
  Outer o;
  o.id = -42;
  o.colour = Colour::Blue;
  o.inners = {{"first", {1.0, -0.0, std::numeric_limits<double>::quiet_NaN()}}, {"", {}}};
  o.table[{1, "x"}] = 0.1;
  o.table[{-3, ""}] = std::numeric_limits<double>::infinity();
  o.pods = {Pod{1, 2.5}, Pod{-7, 1e-300}};
  o.maybe = 123456789012345L;
  o.flags = {true, false, true};
  o.matrix = cwm::Mat<double>(2, 3);
  o.matrix << 1, 2, 3, 4, 5, 6.125;
  o.pair_like = {1.5f, "tuple"};
  return o;
}

TEST(StudyCodec, EveryShapeRoundTripsBitForBit) {
  const Outer o = sample();
  const Outer back = codec::from_bytes<Outer>(codec::to_bytes(o));
  EXPECT_EQ(back.id, o.id);
  EXPECT_EQ(back.colour, o.colour);
  ASSERT_EQ(back.inners.size(), 2u);
  EXPECT_EQ(back.inners[0].name, "first");
  ASSERT_EQ(back.inners[0].values.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_TRUE(same_bits(back.inners[0].values[i], o.inners[0].values[i]));
  EXPECT_TRUE(back.inners[1].name.empty() && back.inners[1].values.empty());
  EXPECT_EQ(back.table, o.table);
  EXPECT_EQ(back.pods[1].a, -7);
  EXPECT_TRUE(same_bits(back.pods[1].b, 1e-300));
  EXPECT_EQ(back.maybe, o.maybe);
  EXPECT_FALSE(back.none.has_value());
  EXPECT_EQ(back.flags, o.flags);
  EXPECT_EQ(back.matrix.rows(), 2);
  EXPECT_EQ(back.matrix.cols(), 3);
  EXPECT_EQ(back.matrix, o.matrix);
  EXPECT_EQ(back.pair_like, o.pair_like);
  // Encoding the decoded value gives the same bytes.
  EXPECT_EQ(codec::to_bytes(back), codec::to_bytes(o));
}

TEST(StudyCodec, TruncatedOrMismatchedBytesAreAnInputError) {
  const std::vector<std::byte> bytes = codec::to_bytes(sample());
  for (std::size_t cut : {std::size_t{0}, std::size_t{3}, bytes.size() / 2, bytes.size() - 1}) {
    const std::span<const std::byte> part(bytes.data(), cut);
    EXPECT_THROW(codec::from_bytes<Outer>(part), cwm::InputError) << "cut at " << cut;
  }
  // A string whose length field claims more than is there.
  std::vector<std::byte> lie = codec::to_bytes(std::string("abc"));
  lie[0] = std::byte{0xff};
  EXPECT_THROW(codec::from_bytes<std::string>(lie), cwm::InputError);
  // Bytes left over: the wrong type.
  EXPECT_THROW(codec::from_bytes<int>(codec::to_bytes(std::pair<int, int>{1, 2})), cwm::InputError);
}

TEST(StudyCodec, DistributedForOnOneRankFillsEverySlot) {
  std::vector<Inner> out(5);
  std::vector<double> second(5);
  distributed_for(
      out.size(), 2, [&](std::size_t i) { out[i] = {std::to_string(i), {double(i)}}, second[i] = 0.5 * double(i); },
      [&](std::size_t i) { return std::tie(out[i], second[i]); });
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].name, std::to_string(i));
    EXPECT_EQ(second[i], 0.5 * double(i));
  }
}

}  // namespace
