// Scalar functions that work for double, float and ceres::Jet alike. The reference clamps
// with torch.clamp / max; here a clamp is a branch on the value, so a Jet carries a zero
// derivative on the clamped side exactly as autograd does.
#pragma once
#include <cmath>
#include <type_traits>

namespace cwm {

using std::abs;
using std::exp;
using std::log;
using std::log1p;
using std::sqrt;
using std::tanh;

template <class T>
T atanh_(const T& x) {
  if constexpr (std::is_arithmetic_v<T>) {
    return std::atanh(x);
  } else if constexpr (requires { x.a; x.v; }) {
    // ceres::Jet has no atanh. Its value is std::atanh of the value, so a Jet evaluation agrees
    // with the double one bit for bit (the identity 1/2 (log1p(x) - log1p(-x)) differs from
    // std::atanh in the last bit for about a quarter of arguments); d atanh(x) = dx / (1 - x^2).
    T r;
    r.a = atanh_(x.a);
    r.v = x.v / (decltype(x.a)(1) - x.a * x.a);
    return r;
  } else {
    using std::log1p;
    return T(0.5) * (log1p(x) - log1p(-x));
  }
}

template <class T, class S>
T clamp_min(const T& x, S lo) {
  return x < T(lo) ? T(lo) : x;
}
template <class T, class S>
T clamp_max(const T& x, S hi) {
  return x > T(hi) ? T(hi) : x;
}
template <class T, class S1, class S2>
T clamp(const T& x, S1 lo, S2 hi) {
  return clamp_max(clamp_min(x, lo), hi);
}

// softplus as torch computes it: log(1 + e^x), and x itself above the threshold 20.
template <class T>
T softplus(const T& x) {
  return x > T(20) ? x : T(log1p(exp(x)));
}

// The value part of a scalar (a Jet's .a), for decisions such as argmax that carry no derivative.
template <class T>
double value_of(const T& x) {
  if constexpr (std::is_arithmetic_v<T>) {
    return static_cast<double>(x);
  } else {
    return static_cast<double>(x.a);
  }
}

}  // namespace cwm
