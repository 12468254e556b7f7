// The one Philox module: every counter-based scalar draw of the toolkit (Random123's Philox).
//
// cwm::philox_normal (and its CDF image philox_normal_uniform) is keyed by (seed, call, b, d):
// the thermostat noise (random/noise.hpp), the parameter initialisation (model/model_io.cpp) and
// the fits' samples draw from it.
//
// cwm::data::philox_* serve synthetic data and the trainer's batch order. Every such draw is a
// pure function of (seed, stream, i, j): Philox4x32-10 keyed by the seed, with the counter
// (i low, i high, j, stream). Streams keep unrelated uses apart (chart centers, actions, jump
// decisions, the epoch permutation, ...), so generating more sequences or splitting a batch
// differently never changes the draws of the others. The thermostat noise uses philox_normal
// under a different key (see the callers).
#pragma once
#include <Random123/philox.h>

#include <cmath>
#include <cstdint>
#include <numbers>

namespace cwm {

// Standard normal (b, d) of draw `call` for `seed`, by Box-Muller on two Philox4x32-10 words.
inline double philox_normal(std::uint64_t seed, std::uint64_t call, std::uint64_t b, std::uint64_t d) {
  using G = r123::Philox4x32;
  G gen;
  G::ctr_type c = {{static_cast<std::uint32_t>(call), static_cast<std::uint32_t>(call >> 32),
                    static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(d)}};
  G::key_type k = {{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)}};
  const G::ctr_type r = gen(c, k);
  // Two 32-bit words each make one uniform in (0, 1]; 2^-32 resolution is ample for a thermostat
  // and keeps log() finite.
  const double u1 = (static_cast<double>(r[0]) + 1.0) * 0x1p-32;
  const double u2 = (static_cast<double>(r[1]) + 0.5) * 0x1p-32;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

// Uniform in (0, 1) as the standard normal CDF of philox_normal's draw: Phi(x) = erfc(-x / sqrt 2) / 2.
inline double philox_normal_uniform(std::uint64_t seed, std::uint64_t call, std::uint64_t b, std::uint64_t d) {
  return 0.5 * std::erfc(-philox_normal(seed, call, b, d) / std::sqrt(2.0));
}

}  // namespace cwm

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
