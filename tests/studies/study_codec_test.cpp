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
#include "common/fits_codec.hpp"
#include "core/types.hpp"
#include "integrators/fields/field_spec.hpp"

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

// A class whose state follows from its constructor's argument (a table derived from it), with no
// default constructor: encoded as the argument, rebuilt on decode; a blank for creating one.
class Squares {
 public:
  explicit Squares(int n) : n_(n) {
    for (int i = 0; i < n; ++i) table_.push_back(i * i);
  }
  int n() const { return n_; }
  const std::vector<int>& table() const { return table_; }

 private:
  int n_;
  std::vector<int> table_;
};
CWM_CODEC_REBUILT_FROM(Squares, s, s.n())
CWM_CODEC_BLANK(Squares, Squares(0))

// A struct holding one, so not default-constructible either.
struct Holder {
  Squares squares;
  std::string label;
  CWM_CODEC_FIELDS(squares, label)
};
CWM_CODEC_BLANK(Holder, Holder{Squares(0), ""})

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

TEST(StudyCodec, RebuiltAndBlankTypesRoundTrip) {
  const Squares back = codec::from_bytes<Squares>(codec::to_bytes(Squares(5)));
  EXPECT_EQ(back.n(), 5);
  EXPECT_EQ(back.table(), (std::vector<int>{0, 1, 4, 9, 16}));
  // Created by decode inside an optional, a vector and a map, from their blanks.
  std::optional<Holder> one = Holder{Squares(3), "three"};
  const auto o = codec::from_bytes<std::optional<Holder>>(codec::to_bytes(one));
  ASSERT_TRUE(o.has_value());
  EXPECT_EQ(o->squares.table(), (std::vector<int>{0, 1, 4}));
  EXPECT_EQ(o->label, "three");
  const std::vector<Holder> many = {{Squares(1), "a"}, {Squares(4), "b"}};
  const auto v = codec::from_bytes<std::vector<Holder>>(codec::to_bytes(many));
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[1].squares.table(), many[1].squares.table());
  EXPECT_EQ(v[1].label, "b");
  std::map<int, Squares> m;
  m.emplace(2, Squares(2));
  const auto mb = codec::from_bytes<std::map<int, Squares>>(codec::to_bytes(m));
  EXPECT_EQ(mb.at(2).table(), (std::vector<int>{0, 1}));
  // A rebuilt value whose argument is corrupt fails as its constructor would, or as truncation.
  EXPECT_THROW(codec::from_bytes<Squares>(std::span<const std::byte>(codec::to_bytes(Squares(2)).data(), 2)),
               cwm::InputError);
}

// The fits' results as the studies gather them (fits_codec.hpp): a real Ceres fit, back whole.
TEST(StudyCodec, HodgeFitResultsRoundTripWhole) {
  using namespace cwm::fits;
  HodgeFitOptions o;
  o.phi_degree = 2, o.curl_degree = 1, o.samples = 80, o.seed = 3;
  o.boundary = PotentialBoundary::Free;
  const auto field = cwm::fields::make_field<double>("hyperbolic-drive:alpha=0.5", 3);
  const HodgeFitResult r = fit_hodge(field_part(*field, FieldPart::Force), 3, o);
  const std::vector<std::byte> bytes = codec::to_bytes(std::optional<HodgeFitResult>(r));
  const auto back = codec::from_bytes<std::optional<HodgeFitResult>>(bytes);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->basis.describe(), r.basis.describe());
  EXPECT_EQ(back->basis.boundary(), PotentialBoundary::Free);
  EXPECT_EQ(back->basis.size(), r.basis.size());
  EXPECT_EQ(back->phi_coef, r.phi_coef);
  EXPECT_EQ(back->curl_coef, r.curl_coef);
  EXPECT_EQ(back->z, r.z);
  EXPECT_EQ(back->f, r.f);
  EXPECT_TRUE(same_bits(back->holdout.residual, r.holdout.residual));
  EXPECT_TRUE(same_bits(back->fit.conservative, r.fit.conservative));
  EXPECT_EQ(back->parameters, r.parameters);
  EXPECT_EQ(back->linear_solver, r.linear_solver);
  EXPECT_EQ(back->termination, r.termination);
  EXPECT_EQ(back->converged, r.converged);
  EXPECT_EQ(codec::to_bytes(back), bytes);
  // The rebuilt basis evaluates as the original.
  cwm::Mat<double> g1, s1, g2, s2;
  r.basis.evaluate(r.z, r.phi_coef, r.curl_coef, g1, s1);
  back->basis.evaluate(r.z, r.phi_coef, r.curl_coef, g2, s2);
  EXPECT_EQ(g1, g2);
  EXPECT_EQ(s1, s2);

  IdentifyResult id;
  id.fitted = {ParamId::Gamma, ParamId::KickWeight};
  id.estimate[ParamId::Alpha] = 0.25;
  id.std_error[1] = std::numeric_limits<double>::quiet_NaN();
  id.termination = "CONVERGENCE";
  id.scheme = "seed";
  const auto ib = codec::from_bytes<IdentifyResult>(codec::to_bytes(id));
  EXPECT_EQ(ib.fitted, id.fitted);
  EXPECT_EQ(ib.estimate[ParamId::Alpha], 0.25);
  EXPECT_TRUE(std::isnan(ib.std_error[1]));
  EXPECT_EQ(ib.termination, "CONVERGENCE");
  EXPECT_EQ(ib.scheme, "seed");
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
