// The counter-based normal streams (random/noise.hpp): each is standard normal, and a row's
// draws depend on (seed, call, row) only, never on the batch size or on what was drawn before.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "random/noise.hpp"

namespace cwm {
namespace {

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

class Streams : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<NoiseSource<double>> make(std::uint64_t seed, std::uint64_t first_call = 0) const {
    return make_noise<double>(parse_noise_stream(GetParam()), seed, first_call);
  }
};

TEST_P(Streams, AreStandardNormal) {
  // 2^18 draws: mean, variance and kurtosis within 5 standard errors, and the Kolmogorov-Smirnov
  // distance to Phi below its 0.1% critical value 1.95 / sqrt(n).
  const auto noise = make(11);
  Mat<double> xi(1024, 16);
  std::vector<double> x;
  for (int call = 0; call < 16; ++call) {
    noise->normal(xi);
    x.insert(x.end(), xi.data(), xi.data() + xi.size());
  }
  const double n = double(x.size());
  double m1 = 0, m2 = 0, m4 = 0;
  for (double v : x) m1 += v, m2 += v * v, m4 += v * v * v * v;
  m1 /= n, m2 /= n, m4 /= n;
  EXPECT_NEAR(m1, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(m2, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(m4, 3.0, 5.0 * std::sqrt(96.0 / n));
  std::sort(x.begin(), x.end());
  double ks = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double F = normal_cdf(x[i]);
    ks = std::max({ks, std::abs(F - double(i) / n), std::abs(F - double(i + 1) / n)});
  }
  EXPECT_LT(ks, 1.95 / std::sqrt(n));
}

TEST_P(Streams, RowsDependOnSeedCallAndRowOnly) {
  Mat<double> big(7, 5), small(3, 5), again(3, 5);
  const auto a = make(3), b = make(3);
  a->normal(big);
  b->normal(small);
  EXPECT_EQ(Mat<double>(big.topRows(3)), small);  // the batch size does not matter
  a->normal(big);
  b->normal(again);
  EXPECT_EQ(Mat<double>(big.topRows(3)), again);  // nor does what an earlier call drew
  EXPECT_NE(again, small);                          // consecutive calls are new draws
  Mat<double> later(3, 5);
  make(3, 1)->normal(later);  // first_call skips ahead without drawing
  EXPECT_EQ(later, again);
  Mat<double> other(3, 5);
  make(4)->normal(other);
  EXPECT_NE(other, small);
}

INSTANTIATE_TEST_SUITE_P(AllStreams, Streams, ::testing::Values("philox", "philox-ziggurat"),
                         [](const auto& info) {
                           std::string n = info.param;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

TEST(NoiseStreams, AreNamedAndDistinct) {
  for (const auto& [name, doc] : noise_stream_docs()) EXPECT_NO_THROW(parse_noise_stream(name)) << name;
  EXPECT_THROW(parse_noise_stream("mt19937"), InputError);
  // The default stream is the one PhiloxNoise draws (the shipped model was trained on it).
  Mat<double> d(2, 3), p(2, 3), z(2, 3);
  make_noise<double>(NoiseStream::Philox, 5)->normal(d);
  PhiloxNoise<double>(5).normal(p);
  EXPECT_EQ(d, p);
  make_noise<double>(NoiseStream::PhiloxZiggurat, 5)->normal(z);
  EXPECT_NE(z, p);
}

}  // namespace
}  // namespace cwm
