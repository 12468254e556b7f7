// Sources of the thermostat's Gaussian draws.
//
// PhiloxNoise is counter-based: draw number n, row b, column d is a pure function of
// (seed, n, b, d), so results never depend on how a batch is split across threads.
// TensorNoise replays an explicit [H, N, B, D] tensor (the golden files' input.noise) in call order.
#pragma once
#include <Random123/philox.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>

#include "core/types.hpp"

namespace cwm {

template <class T>
class NoiseSource {
 public:
  virtual ~NoiseSource() = default;
  // Fills xi [B, D] with independent standard normal draws; consecutive calls give new draws.
  virtual void normal(Mat<T>& xi) = 0;
};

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

template <class T>
class PhiloxNoise final : public NoiseSource<T> {
 public:
  explicit PhiloxNoise(std::uint64_t seed, std::uint64_t first_call = 0) : seed_(seed), call_(first_call) {}
  void normal(Mat<T>& xi) override {
    for (Index b = 0; b < xi.rows(); ++b)
      for (Index d = 0; d < xi.cols(); ++d) xi(b, d) = T(philox_normal(seed_, call_, b, d));
    ++call_;
  }
  std::uint64_t calls() const { return call_; }

 private:
  std::uint64_t seed_;
  std::uint64_t call_;
};

// Replays draws stored as consecutive [B, D] blocks (a row-major [H, N, B, D] tensor).
template <class T>
class TensorNoise final : public NoiseSource<T> {
 public:
  TensorNoise(std::vector<double> values, Index rows, Index cols)
      : values_(std::move(values)), rows_(rows), cols_(cols) {}
  void normal(Mat<T>& xi) override {
    if (xi.rows() != rows_ || xi.cols() != cols_)
      throw InputError("noise tensor has blocks of shape [" + std::to_string(rows_) + ", " +
                       std::to_string(cols_) + "], the integrator asked for [" +
                       std::to_string(xi.rows()) + ", " + std::to_string(xi.cols()) + "]");
    const size_t n = static_cast<size_t>(rows_ * cols_);
    if (offset_ + n > values_.size()) throw InputError("noise tensor exhausted: it holds fewer draws than the rollout needs");
    for (size_t i = 0; i < n; ++i) xi.data()[i] = T(values_[offset_ + i]);
    offset_ += n;
  }

 private:
  std::vector<double> values_;
  Index rows_, cols_;
  size_t offset_ = 0;
};

// No noise at all (the deterministic supervised integration sets c2 = 0 instead, but a zero
// source is handy for T_c = 0 studies).
template <class T>
class ZeroNoise final : public NoiseSource<T> {
 public:
  void normal(Mat<T>& xi) override { xi.setZero(); }
};

}  // namespace cwm
