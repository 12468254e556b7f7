// Enumeration of the graded monomial set (monomials.hpp).
#include "integrators/fits/monomials.hpp"

#include <map>

namespace cwm::fits {

int64_t monomial_count(int dim, int degree, int64_t cap) {
  if (degree < 0) return 0;
  // C(dim + degree, degree) = prod_{k=1..degree} (dim + k) / k, exact at every step.
  int64_t c = 1;
  for (int k = 1; k <= degree; ++k) {
    c = c * (dim + k) / k;
    if (c > cap) return -1;
  }
  return c;
}

MonomialSet::MonomialSet(int dim, int degree) : dim_(dim), degree_(degree) {
  if (dim < 1) throw InputError("monomial basis: dimension must be >= 1, got " + std::to_string(dim));
  if (degree < -1) throw InputError("monomial basis: degree must be >= -1 (-1: empty), got " + std::to_string(degree));
  if (monomial_count(dim, degree) < 0)
    throw InputError("monomial basis: degree " + std::to_string(degree) + " in " + std::to_string(dim) +
                     " variables has more than " + std::to_string(kMaxSize) + " monomials");
  if (degree < 0) return;
  std::map<std::vector<int>, Index> index;
  const auto add = [&](const std::vector<int>& a, int deg, Index parent, int var) {
    index.emplace(a, size());
    exps_.insert(exps_.end(), a.begin(), a.end());
    deg_.push_back(deg);
    parent_.push_back(parent);
    var_.push_back(var);
  };
  add(std::vector<int>(static_cast<size_t>(dim), 0), 0, -1, -1);
  // Degree k from degree k - 1: multiply by x_j for every j >= the last variable that occurs, so
  // each exponent vector is produced exactly once.
  Index first = 0, end = 1;
  for (int deg = 1; deg <= degree; ++deg) {
    for (Index k = first; k < end; ++k) {
      int last = 0;
      for (int i = 0; i < dim; ++i)
        if (exponent(k, i) > 0) last = i;
      for (int j = last; j < dim; ++j) {
        std::vector<int> a(exps_.begin() + k * dim, exps_.begin() + (k + 1) * dim);
        ++a[static_cast<size_t>(j)];
        add(a, deg, k, j);
      }
    }
    first = end;
    end = size();
  }
  lower_.assign(static_cast<size_t>(size() * dim), -1);
  for (Index k = 0; k < size(); ++k)
    for (int i = 0; i < dim; ++i) {
      if (exponent(k, i) == 0) continue;
      std::vector<int> a(exps_.begin() + k * dim, exps_.begin() + (k + 1) * dim);
      --a[static_cast<size_t>(i)];
      lower_[static_cast<size_t>(k * dim + i)] = index.at(a);
    }
}

std::string MonomialSet::text(Index k) const {
  std::string s;
  for (int i = 0; i < dim_; ++i) {
    const int e = exponent(k, i);
    if (e == 0) continue;
    if (!s.empty()) s += '*';
    s += 'x';
    s += std::to_string(i);
    if (e > 1) {
      s += '^';
      s += std::to_string(e);
    }
  }
  return s.empty() ? "1" : s;
}

}  // namespace cwm::fits
