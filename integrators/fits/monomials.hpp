// The monomials x^a (a in N^D, |a| <= p) of a polynomial basis, in graded order: degree 0, then
// every degree-1 monomial, and so on. Each monomial of degree k >= 1 is stored as a monomial of
// degree k - 1 times one coordinate, so all values follow from one multiplication each, and for
// every coordinate i with a_i > 0 the index of x^(a - e_i) is stored, so the partial derivatives
// d/dx_i x^a = a_i x^(a - e_i) are exact and cost one multiplication each.
//
// The set has C(D + p, p) members: 17 for (D, p) = (16, 1), 153 for (16, 2), 969 for (16, 3).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace cwm::fits {

class MonomialSet {
 public:
  // Every monomial of total degree <= `degree` in `dim` variables. degree = -1 gives the empty set.
  // Throws InputError for dim < 1, degree < -1, or more than kMaxSize monomials.
  MonomialSet(int dim, int degree);

  static constexpr Index kMaxSize = 200000;

  int dim() const { return dim_; }
  int degree() const { return degree_; }
  Index size() const { return Index(parent_.size()); }
  // The exponent a_i of coordinate i in monomial k.
  int exponent(Index k, int i) const { return exps_[static_cast<size_t>(k * dim_ + i)]; }
  // The total degree of monomial k.
  int total_degree(Index k) const { return deg_[static_cast<size_t>(k)]; }
  // "x0^2*x3" style text of monomial k ("1" for the constant).
  std::string text(Index k) const;

  // m[k] = x^(a_k) for k = 0..size()-1.
  template <class T>
  void values(const T* x, T* m) const {
    if (size() == 0) return;
    m[0] = T(1);
    for (Index k = 1; k < size(); ++k) m[k] = m[parent_[static_cast<size_t>(k)]] * x[var_[static_cast<size_t>(k)]];
  }

  // dm[k * D + i] = d/dx_i x^(a_k), given the values m from values().
  template <class T>
  void gradients(const T* m, T* dm) const {
    for (Index k = 0; k < size(); ++k)
      for (int i = 0; i < dim_; ++i) {
        const Index lo = lower_[static_cast<size_t>(k * dim_ + i)];
        dm[k * dim_ + i] = lo < 0 ? T(0) : T(double(exponent(k, i))) * m[lo];
      }
  }

 private:
  int dim_, degree_;
  std::vector<int> exps_;     // size() x dim_
  std::vector<int> deg_;      // size()
  std::vector<Index> parent_; // monomial k = monomial parent_[k] * x_{var_[k]} (k >= 1)
  std::vector<int> var_;
  std::vector<Index> lower_;  // size() x dim_: index of x^(a - e_i), -1 when a_i = 0
};

// C(dim + degree, degree), or -1 when it exceeds `cap`.
int64_t monomial_count(int dim, int degree, int64_t cap = MonomialSet::kMaxSize);

}  // namespace cwm::fits
