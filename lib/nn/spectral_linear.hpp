// SpectralLinear in eval mode (REFERENCE.md 2): three power iterations from the stored vector u,
// sigma = |u^T W v|, weight W / max(sigma, 1). Training mode writes the final u back; the caller
// decides that by passing u_out.
#pragma once
#include "core/scalar.hpp"
#include "core/types.hpp"

namespace cwm::nn {

inline constexpr int kPowerIterations = 3;
inline constexpr double kNormalizeEps = 1e-12;

template <class T>
Vec<T> normalized(const Vec<T>& x) {
  using std::sqrt;
  const T n = sqrt(x.squaredNorm());
  return x / clamp_min(n, kNormalizeEps);
}

// The spectral norm estimate sigma of W [out, in] from the buffer u [out].
template <class T>
T spectral_sigma(const Mat<T>& W, const Vec<T>& u0, Vec<T>* u_final = nullptr) {
  using std::abs;
  Vec<T> u = u0, v;
  for (int i = 0; i < kPowerIterations; ++i) {
    v = normalized<T>(W.transpose() * u);
    u = normalized<T>(W * v);
  }
  if (u_final) *u_final = u;
  return abs(u.dot(W * v));
}

// W / max(sigma, 1): the weight the layer actually applies.
template <class T>
Mat<T> spectral_weight(const Mat<T>& W, const Vec<T>& u0, Vec<T>* u_final = nullptr) {
  const T sigma = spectral_sigma(W, u0, u_final);
  return W / clamp_min(sigma, 1.0);
}

// A SpectralLinear layer's parameters: weight [out, in] and the power-iteration buffer _u [out].
template <class T>
struct SpectralLinear {
  Mat<T> weight;  // [out, in]
  Mat<T> u;       // [out, 1]
  Mat<T> effective() const { return spectral_weight<T>(weight, Vec<T>(u.col(0))); }
};

}  // namespace cwm::nn
