// Sources of the thermostat's Gaussian draws.
//
// PhiloxNoise is counter-based: draw number n, row b, column d is a pure function of
// (seed, n, b, d), so results never depend on how a batch is split across threads.
// PhiloxZigguratNoise is counter-based per row instead (row b of draw n is a pure function of
// (seed, n, b)) and about five times cheaper; it is a different stream (NoiseStream below).
// TensorNoise replays an explicit [H, N, B, D] tensor (the golden files' input.noise) in call order.
#pragma once
// philox.h first: MicroURNG.hpp uses the feature macros it defines.
#include <Random123/philox.h>
// clang-format off
#include <Random123/MicroURNG.hpp>
// clang-format on

#include <boost/random/normal_distribution.hpp>

#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "core/types.hpp"
#include "random/philox.hpp"

namespace cwm {

template <class T>
class NoiseSource {
 public:
  virtual ~NoiseSource() = default;
  // Fills xi [B, D] with independent standard normal draws; consecutive calls give new draws.
  virtual void normal(Mat<T>& xi) = 0;
};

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

// Row b of draw `call`: Boost.Random's ziggurat normal_distribution fed by the 64-bit words of
// Philox4x64-10 with key (seed, 0) and counters (call, b, 0, k), k = 0, 1, ... (r123::MicroURNG
// numbers k in the counter's high bits). One word makes one normal in ~99% of draws (the
// ziggurat's rectangles); the rest take a few more. Per normal this costs about a fifth of
// philox_normal's full Philox call, log and cos (tests/bench/integrators_bench.cpp, noise/*).
template <class T>
class PhiloxZigguratNoise final : public NoiseSource<T> {
 public:
  explicit PhiloxZigguratNoise(std::uint64_t seed, std::uint64_t first_call = 0) : seed_(seed), call_(first_call) {}
  void normal(Mat<T>& xi) override {
    using G = r123::Philox4x64;
    boost::random::normal_distribution<double> unit;  // stateless: no value carried between rows
    for (Index b = 0; b < xi.rows(); ++b) {
      r123::MicroURNG<G> words(G(), G::ctr_type{{call_, static_cast<std::uint64_t>(b), 0, 0}},
                               G::ukey_type{{seed_, 0}});
      for (Index d = 0; d < xi.cols(); ++d) xi(b, d) = T(unit(words));
    }
    ++call_;
  }
  std::uint64_t calls() const { return call_; }

 private:
  std::uint64_t seed_;
  std::uint64_t call_;
};

// The counter-based streams by name, for the CLI and the benchmarks. `philox` is the default
// everywhere: the shipped model was trained on it and every committed result was drawn from it.
enum class NoiseStream { Philox, PhiloxZiggurat };

struct NoiseStreamInfo {
  std::string name;
  NoiseStream stream;
  std::string doc;
};

// The one list of streams: parse_noise_stream() and noise_stream_docs() both read it.
inline const std::vector<NoiseStreamInfo>& noise_streams() {
  static const std::vector<NoiseStreamInfo> streams = {
      {"philox", NoiseStream::Philox,
       "Box-Muller cos on two words of one Philox4x32-10 call per normal (the default stream)"},
      {"philox-ziggurat", NoiseStream::PhiloxZiggurat,
       "Boost's ziggurat on Philox4x64-10 words, counter per row (about 5x cheaper)"}};
  return streams;
}

inline std::vector<std::pair<std::string, std::string>> noise_stream_docs() {
  std::vector<std::pair<std::string, std::string>> docs;
  for (const NoiseStreamInfo& s : noise_streams()) docs.emplace_back(s.name, s.doc);
  return docs;
}

inline NoiseStream parse_noise_stream(const std::string& name) {
  std::string names;
  for (const NoiseStreamInfo& s : noise_streams()) {
    if (s.name == name) return s.stream;
    names += (names.empty() ? "" : ", ") + s.name;
  }
  throw InputError("unknown noise stream '" + name + "' (" + names + ")");
}

template <class T>
std::unique_ptr<NoiseSource<T>> make_noise(NoiseStream stream, std::uint64_t seed, std::uint64_t first_call = 0) {
  if (stream == NoiseStream::PhiloxZiggurat) return std::make_unique<PhiloxZigguratNoise<T>>(seed, first_call);
  return std::make_unique<PhiloxNoise<T>>(seed, first_call);
}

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
