// Reverse mode of SpectralLinear's effective weight W_eff = W / max(sigma, 1) (REFERENCE.md 2).
//
// sigma = |u^T W v| comes from three power iterations started at the buffer _u. The reference
// differentiates W / max(sigma, 1) through sigma with the final u and v held constant (the
// usual spectral-norm gradient: dsigma/dW = sign(u^T W v) u v^T); the golden gradients confirm it
// (tests/losses/golden_grad_test.cpp). When sigma <= 1 the layer is the identity on W.
#pragma once
#include "nn/spectral_linear.hpp"

namespace cwm::nn {

// What the reverse pass needs from one forward evaluation of the layer.
template <class T>
struct SpectralTape {
  Mat<T> W_eff;  // the weight the layer applied
  Vec<T> u, v;   // final power-iteration vectors
  T uWv = T(0);  // u^T W v (sigma = |uWv|)
  T sigma = T(0);
};

// The same power iteration as spectral_sigma, keeping u and v; W_eff is effective() bit for bit.
template <class T>
SpectralTape<T> spectral_forward(const SpectralLinear<T>& s) {
  SpectralTape<T> t;
  const Mat<T>& W = s.weight;
  Vec<T> u = s.u.col(0), v;
  for (int i = 0; i < kPowerIterations; ++i) {
    v = normalized<T>(W.transpose() * u);
    u = normalized<T>(W * v);
  }
  using std::abs;
  t.uWv = u.dot(W * v);
  t.sigma = abs(t.uWv);
  t.u = u, t.v = v;
  t.W_eff = s.effective();
  return t;
}

// dW += d(W_eff)/dW applied to dW_eff.
template <class T>
void spectral_backward(const SpectralLinear<T>& s, const SpectralTape<T>& t, const Mat<T>& dW_eff, Mat<T>& dW) {
  if (t.sigma < T(1)) {  // max(sigma, 1) = 1 (clamped): W_eff = W
    dW += dW_eff;
    return;
  }
  const Mat<T>& W = s.weight;
  // W_eff = W / sigma: dW = dW_eff / sigma - (<dW_eff, W> / sigma^2) dsigma/dW
  const T dsigma = -(dW_eff.array() * W.array()).sum() / (t.sigma * t.sigma);
  const T sgn = t.uWv < T(0) ? T(-1) : T(1);
  dW += dW_eff / t.sigma + (dsigma * sgn) * (t.u * t.v.transpose());
}

// Training mode (REFERENCE.md 2): the buffer becomes the final power-iteration vector.
template <class T>
void spectral_write_back(SpectralLinear<T>& s) {
  Vec<T> u;
  spectral_sigma<T>(s.weight, Vec<T>(s.u.col(0)), &u);
  s.u.col(0) = u;
}

}  // namespace cwm::nn
