// The world model's Hodge diagnostic (REFERENCE.md 4 step 2) as an observer of the stepper's
// R sub-steps: the rotation's momentum change over tau is the solenoidal force f_sol, the field's
// force at the same z the conservative one, and the harmonic remainder is what neither explains.
// Each R sub-step overwrites the result, so after a step it holds the last rotation's.
#pragma once
#include <algorithm>

#include "geometry/poincare.hpp"
#include "integrators/schemes/step_observer.hpp"

namespace cwm {

template <class T>
struct HodgeDiagnostics {
  Mat<T> harmonic;                         // [B, D]
  Vec<T> conservative_ratio, solenoidal_ratio, harmonic_ratio;  // [B]
};

template <class T>
HodgeDiagnostics<T> hodge_decompose(const Mat<T>& total, const Mat<T>& cons, const Mat<T>& sol) {
  HodgeDiagnostics<T> d;
  d.harmonic = total - cons - sol;
  const Vec<T> nt = geom::norms(total), nc = geom::norms(cons), ns = geom::norms(sol), nh = geom::norms(d.harmonic);
  const Index B = total.rows();
  d.conservative_ratio.resize(B), d.solenoidal_ratio.resize(B), d.harmonic_ratio.resize(B);
  for (Index b = 0; b < B; ++b) {
    const T den = clamp_min(nt(b), 1e-8);
    d.conservative_ratio(b) = nc(b) / den;
    d.solenoidal_ratio(b) = ns(b) / den;
    d.harmonic_ratio(b) = nh(b) / den;
  }
  return d;
}

// Fills `out` at every R sub-step (rotation on or not, as the reference does).
template <class T>
class HodgeObserver {
 public:
  explicit HodgeObserver(HodgeDiagnostics<T>& out) : out_(out) {}
  void before(const SubStepEvent<T>& e) {
    if (e.letter() == 'R') p_minus_ = e.p();
  }
  void after(const SubStepEvent<T>& e) {
    if (e.letter() != 'R') return;
    const FieldValues<T>& v = e.values();
    const Mat<T> f_sol = (e.p() - p_minus_) / T(std::max(e.tau, 1e-8));
    out_ = hodge_decompose<T>(Mat<T>(v.force + f_sol), v.force, f_sol);
  }

 private:
  HodgeDiagnostics<T>& out_;
  Mat<T> p_minus_;
};

}  // namespace cwm
