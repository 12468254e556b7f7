// Checks a reverse-mode gradient against forward-mode ceres::Jet derivatives and central finite
// differences along random directions.
//
// f is a generic callable taking std::vector<Mat<T>> (T = double or Jet) and returning a scalar
// T; `grads` are the reverse-mode cotangents of f at x, one per input. For each random
// direction d: <grads, d> must equal the Jet derivative of f(x + t d) at t = 0 to ~rounding, and
// the central difference (f(x + h d) - f(x - h d)) / 2h to ~h^2.
#pragma once
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/types.hpp"

namespace cwm::test {

using Jet = ceres::Jet<double, 1>;

inline Mat<double> random_matrix(Index r, Index c, std::mt19937_64& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Mat<double> m(r, c);
  for (Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  return m;
}

// Random points strictly inside the ball, radius uniform in [0, rmax).
inline Mat<double> random_ball_points(Index r, Index D, std::mt19937_64& rng, double rmax = 0.9) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, rmax);
  Mat<double> m(r, D);
  for (Index i = 0; i < r; ++i) {
    for (Index j = 0; j < D; ++j) m(i, j) = n(rng);
    m.row(i) *= u(rng) / m.row(i).norm();
  }
  return m;
}

inline Mat<Jet> jet_along(const Mat<double>& x, const Mat<double>& d) {
  Mat<Jet> j(x.rows(), x.cols());
  for (Index i = 0; i < x.size(); ++i) {
    j.data()[i] = Jet(x.data()[i]);
    j.data()[i].v[0] = d.data()[i];
  }
  return j;
}

struct DirectionalCheck {
  double reverse = 0, jet = 0, fd = 0;
};

template <class F>
DirectionalCheck directional(const F& f, const std::vector<Mat<double>>& x, const std::vector<Mat<double>>& grads,
                             const std::vector<Mat<double>>& d, double h = 1e-6) {
  DirectionalCheck c;
  for (size_t i = 0; i < x.size(); ++i)
    if (grads[i].size()) c.reverse += (grads[i].array() * d[i].array()).sum();
  std::vector<Mat<Jet>> xj;
  for (size_t i = 0; i < x.size(); ++i) xj.push_back(jet_along(x[i], d[i]));
  c.jet = f(xj).v[0];
  std::vector<Mat<double>> xp = x, xm = x;
  for (size_t i = 0; i < x.size(); ++i) xp[i] += h * d[i], xm[i] -= h * d[i];
  c.fd = (f(xp) - f(xm)) / (2 * h);
  return c;
}

// Runs `n` random directions (entries uniform in [-1, 1] on the inputs flagged in `vary`).
template <class F>
::testing::AssertionResult gradient_agrees(const F& f, const std::vector<Mat<double>>& x, const std::vector<Mat<double>>& grads,
                                           std::mt19937_64& rng, int n = 3, double tol_jet = 1e-9, double tol_fd = 1e-6,
                                           std::vector<bool> vary = {}) {
  if (vary.empty()) vary.assign(x.size(), true);
  for (int k = 0; k < n; ++k) {
    std::vector<Mat<double>> d;
    for (size_t i = 0; i < x.size(); ++i)
      d.push_back(vary[i] ? random_matrix(x[i].rows(), x[i].cols(), rng) : Mat<double>(Mat<double>::Zero(x[i].rows(), x[i].cols())));
    const DirectionalCheck c = directional(f, x, grads, d);
    const double scale = std::max(1.0, std::abs(c.jet));
    if (!(std::abs(c.reverse - c.jet) <= tol_jet * scale) || !(std::abs(c.reverse - c.fd) <= tol_fd * scale))
      return ::testing::AssertionFailure() << "direction " << k << ": reverse " << c.reverse << ", jet " << c.jet << ", fd " << c.fd
                                           << " (|rev - jet| = " << std::abs(c.reverse - c.jet) << ", |rev - fd| = " << std::abs(c.reverse - c.fd) << ")";
  }
  return ::testing::AssertionSuccess();
}

// d/ds f(s) at s = 0 by central differences extrapolated once (Richardson):
// (4 D(h/2) - D(h)) / 3 with D(h) = (f(h) - f(-h)) / 2h, error O(h^4). For checks without a Jet
// forward (the exp rotation) that need relative errors well below 1e-6.
template <class F>
double richardson_derivative(const F& f, double h) {
  auto central = [&](double s) { return (f(s) - f(-s)) / (2 * s); };
  return (4 * central(h / 2) - central(h)) / 3;
}

// |a - b| / max(|a|, |b|).
inline double relative_difference(double a, double b) { return std::abs(a - b) / std::max({std::abs(a), std::abs(b), 1e-300}); }

// sum(g .* m): a scalar probe of a matrix-valued function.
template <class T>
T contract(const Mat<T>& m, const Mat<double>& g) {
  T s = T(0);
  for (Index i = 0; i < m.size(); ++i) s += m.data()[i] * T(g.data()[i]);
  return s;
}

}  // namespace cwm::test
