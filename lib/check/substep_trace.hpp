// Sub-step traces for `cwm check` (check_rollout.hpp): where in a horizon step two implementations
// part, down to the sub-step.
//
// The reference's outputs hold one state per horizon step; a port may add its state after every
// sub-step of the integrator as
//   trace.z, trace.p   [H, S, B, D]   (or output.trace.z / output.trace.p)
// with S = N x L: the N BAOAB steps of horizon step t, each of the L = 7 letters of the seed scheme
// "B/2 R B/2 A/2 O A/2 B/2", in order (sub-step s = n L + l is letter l of BAOAB step n), the
// state *after* the letter. The jump, which comes before the integrator, is not a sub-step.
// When both tensors are there, check compares them like the per-step outputs (the same
// tolerances, measured per (t, s) from cwm's own float path) and names the first sub-step where
// the two part: "horizon step 3, sub-step 4 (O)".
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "check/check_rollout.hpp"
#include "integrators/schemes/step_observer.hpp"

namespace cwm::check {

inline constexpr const char* kTraceZ = "trace.z";
inline constexpr const char* kTraceP = "trace.p";

// States after every sub-step, [H, S, B, D] row-major.
struct SubStepTrace {
  Index H = 0, S = 0, B = 0, D = 0;
  std::vector<double> z, p;
  SubStepTrace() = default;
  SubStepTrace(Index H_, Index S_, Index B_, Index D_)
      : H(H_), S(S_), B(B_), D(D_), z(size_t(H * S * B * D)), p(size_t(H * S * B * D)) {}
};

// An observer of the stepper's sub-steps (integrators/step_observer.hpp) filling a trace: the
// k-th sub-step it sees is written at flat index k, counted from seek(t) = horizon step t's first.
template <class T>
class TraceRecorder {
 public:
  explicit TraceRecorder(SubStepTrace& trace) : t_(trace) {}
  void seek(Index horizon_step) { k_ = horizon_step * t_.S; }
  void after(const SubStepEvent<T>& e) {
    if (k_ >= t_.H * t_.S) throw std::logic_error("TraceRecorder: more sub-steps than the trace holds");
    const Mat<T>& z = e.z();
    const Mat<T>& p = e.p();
    double* zo = t_.z.data() + k_ * t_.B * t_.D;
    double* po = t_.p.data() + k_ * t_.B * t_.D;
    for (Index b = 0; b < t_.B; ++b)
      for (Index i = 0; i < t_.D; ++i) zo[b * t_.D + i] = double(z(b, i)), po[b * t_.D + i] = double(p(b, i));
    ++k_;
  }

 private:
  SubStepTrace& t_;
  Index k_ = 0;
};

// The other side's trace: none when it provides neither tensor; an InputError when it provides
// one only, a wrong shape, or a non-finite value.
std::optional<SubStepTrace> read_other_trace(const io::File& other, Index H, Index S, Index B, Index D);

struct SubStepDeparture {
  Index t = 0, s = 0;
  std::string tensor, at;
};

struct TraceComparison {
  std::vector<TensorRow> rows;             // trace.z, trace.p
  std::optional<SubStepDeparture> first;   // the earliest failing (t, s)
};

// Compares the other side's trace with the oracle's: float64 ports at kFloat64Tolerance, float32
// ports at kFloatSlack x the float path's error at (t, s) + kFloorEps float32 eps. Samples and
// steps marked in `excluded` (a jump flip within rounding) are left out, as are those marked in
// `float_excluded` from the float path's error measurement.
TraceComparison compare_traces(const SubStepTrace& oracle, const SubStepTrace& float_path, const SubStepTrace& other,
                               OtherDType dtype, const std::vector<uint8_t>& excluded,
                               const std::vector<uint8_t>& float_excluded);

// "sub-step 4 (O)", and with N > 1 where it is: "sub-step 11 (O; letter 4 of BAOAB step 1 of 3)".
std::string substep_name(const Scheme& scheme, Index N, Index s);

}  // namespace cwm::check
