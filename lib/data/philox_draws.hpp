// Counter-based random draws for synthetic data and for the trainer's batch order.
//
// Every draw is a pure function of (seed, stream, i, j): Philox4x32-10 keyed by the seed, with
// the counter (i low, i high, j, stream). Streams keep unrelated uses apart (chart centers,
// actions, jump decisions, the epoch permutation, ...), so generating more sequences or
// splitting a batch differently never changes the draws of the others. The thermostat noise
// uses integrators/noise.hpp's PhiloxNoise under a different key (see the callers).
#pragma once
#include <Random123/philox.h>

#include <cmath>
#include <cstdint>
#include <numbers>

namespace cwm::data {

// 64 random bits.
inline std::uint64_t philox_bits(std::uint64_t seed, std::uint32_t stream, std::uint64_t i, std::uint32_t j) {
  using G = r123::Philox4x32;
  G gen;
  const G::ctr_type c = {{static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(i >> 32), j, stream}};
  const G::key_type k = {{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)}};
  const G::ctr_type r = gen(c, k);
  return (static_cast<std::uint64_t>(r[0]) << 32) | r[1];
}

// Uniform in [0, 1) with 53 random bits.
inline double philox_unit(std::uint64_t seed, std::uint32_t stream, std::uint64_t i, std::uint32_t j) {
  return double(philox_bits(seed, stream, i, j) >> 11) * 0x1p-53;
}

// Standard normal by Box-Muller on the four words of one block (u1 in (0, 1], so log is finite).
inline double philox_gauss(std::uint64_t seed, std::uint32_t stream, std::uint64_t i, std::uint32_t j) {
  using G = r123::Philox4x32;
  G gen;
  const G::ctr_type c = {{static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(i >> 32), j, stream}};
  const G::key_type k = {{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)}};
  const G::ctr_type r = gen(c, k);
  const std::uint64_t a = (static_cast<std::uint64_t>(r[0]) << 21) ^ r[1];  // 53 bits
  const std::uint64_t b = (static_cast<std::uint64_t>(r[2]) << 21) ^ r[3];
  const double u1 = (static_cast<double>(a) + 1.0) * 0x1p-53;
  const double u2 = static_cast<double>(b) * 0x1p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace cwm::data
