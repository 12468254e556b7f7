// Quantiles of a sample by linear interpolation between order statistics: with the n values
// sorted, x_(0) <= ... <= x_(n-1), the q-quantile is x at the fractional position (n - 1) q
// (numpy's default, Hyndman and Fan's type 7), so q = 0 is the minimum, q = 1 the maximum and a
// single value is every quantile of itself.
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace cwm::train {

// The q-quantile of values already sorted ascending; NaN for an empty sample.
inline double sorted_quantile(const std::vector<double>& sorted, double q) {
  if (!(q >= 0.0 && q <= 1.0)) throw std::invalid_argument("quantile: q must be in [0, 1]");
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double pos = q * double(sorted.size() - 1);
  const size_t lo = size_t(std::floor(pos)), hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - double(lo)) * (sorted[hi] - sorted[lo]);
}

// The q-quantile of unsorted values.
inline double quantile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  return sorted_quantile(values, q);
}

}  // namespace cwm::train
