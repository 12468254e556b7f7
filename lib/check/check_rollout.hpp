// Judging another implementation's rollout against the oracle (`cwm check`, issue 16 item 2).
//
// Given the weights, the inputs (with the injected thermostat draws) and the other
// implementation's outputs under the reference's names, the oracle recomputes the rollout in
// double and compares tensor by tensor, horizon step by horizon step. Two things make this more
// than a diff:
//
// * Tolerances follow the other side's dtype, and for float32 they are measured, not guessed:
//   cwm runs its own float path (the same model cast to float) on the same inputs, and a float32
//   port is allowed kFloatSlack times the float path's error at each (tensor, horizon step) plus
//   a floor of kFloorEps float32 epsilons. A rollout that amplifies rounding (chaotic near the
//   boundary, a large learned curl) thereby gets the tolerance its own float arithmetic earns,
//   and one that does not is held to rounding. float64 ports are held to the 1e-10 (scaled) at
//   which the oracle reproduces the PyTorch implementation's golden vectors.
//
// * Step-wise mode restarts every horizon step t >= 1 from the other side's z_{t-1}, p_{t-1} and
//   router weights (softmax of its chart logits when jumps are on), so each step's error is that
//   step's own, not the rollout's amplification of an earlier one: a departure is pinned to one
//   step and one operation of it (chart predictor, jump decision, the integrator's sub-steps,
//   the potential, the Hodge diagnostic, in the order the step computes them).
//
// A jump decision is the argmax of the Boltzmann logits against the argmax of the router
// weights; when the other side decided differently and the oracle's top-two gap (of either) is
// within the rounding the other's dtype makes of it (measured the same way), the flip is reported
// as a rounding flip, not a failure, and the sample's later steps (whole-rollout mode) or that
// step (step-wise) are left out of the comparison, since they no longer describe the same path.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "io/safetensors.hpp"
#include "model/rollout.hpp"
#include "model/rollout_io.hpp"
#include "model/world_model.hpp"

namespace cwm::check {

enum class OtherDType { Float32, Float64 };
OtherDType parse_other_dtype(const std::string& s);  // "float32" | "float64", else InputError
const char* other_dtype_name(OtherDType d);

inline constexpr double kFloat64Tolerance = 1e-10;  // scaled error |d| / max(1, |oracle|)
inline constexpr double kFloatSlack = 10.0;         // x cwm's own float path error
inline constexpr double kFloorEps = 8.0;            // float32 epsilons, the floor of a float32 tolerance

struct CheckOptions {
  OtherDType dtype = OtherDType::Float64;
  bool stepwise = false;
};

// One compared tensor.
struct TensorRow {
  std::string name;
  std::vector<int64_t> shape;
  bool provided = true;        // false: the other side's file has no such tensor (not a failure)
  double max_abs = 0;          // max |other - oracle| over the compared elements
  double max_scaled = 0;       // max |other - oracle| / max(1, |oracle|)
  double eps_units = 0;        // max_scaled in units of the other side's dtype epsilon
  double tolerance = 0;        // scaled tolerance at the worst element
  int64_t compared = 0, excluded = 0, failing = 0;  // elements
  std::string worst_at;        // "b=2 t=5 i=3" of the largest scaled error (relative to its tolerance)
  int first_failing_step = -1; // horizon step of the earliest failing element (-1: none, or not per step)
  std::string first_failing_at;  // its "b=.. t=.. i=.."
  bool pass = true;
};

struct JumpFlip {
  Index b = 0, t = 0;
  bool other_jumped = false;
  double logit_gap = 0, logit_rounding = 0;    // top-two gap of the Boltzmann logits; its rounding
  double weight_gap = 0, weight_rounding = 0;  // top-two gap of the router weights; its rounding
  bool within_rounding = false;
};

struct Departure {
  Index t = 0;
  std::string operation;  // "chart predictor", "jump decision", ...
  std::string tensor, at;
  int substep = -1;       // with sub-step traces (substep_trace.hpp): the sub-step s in [0, S), else -1
  char letter = 0;        // its letter (B, R, A, O)
};

struct CheckReport {
  CheckOptions options;
  Index B = 0, H = 0;
  std::vector<TensorRow> rows;
  std::vector<JumpFlip> flips;      // every jump decision that differs
  std::optional<Departure> first;   // the earliest failing (step, operation)
  bool pass = true;
};

// Sub-step traces: when the other side's outputs also hold trace.z and trace.p (substep_trace.hpp),
// they are compared too and the first departure names the sub-step.
//
// InputError when a provided tensor's shape differs from the oracle's, or when the inputs carry no
// input.noise although the model's thermostat draws (T_c > 0): the other side's draws cannot then
// be reproduced.
CheckReport check_rollout(const WorldModel<double>& m, const RolloutInputs& in, const io::File& other,
                          const CheckOptions& o);

// A rollout's outputs at scalar T (cwm's float path) in double, as the comparison reads them.
template <class T>
RolloutOutput<double> widen(const RolloutOutput<T>& o) {
  RolloutOutput<double> w;
  w.B = o.B, w.H = o.H;
  w.z_trajectory = cast<double>(o.z_trajectory), w.momenta = cast<double>(o.momenta);
  w.chart_logits = cast<double>(o.chart_logits), w.jumped = o.jumped, w.phi_eff = cast<double>(o.phi_eff);
  w.hodge_conservative_ratio = cast<double>(o.hodge_conservative_ratio);
  w.hodge_solenoidal_ratio = cast<double>(o.hodge_solenoidal_ratio);
  w.hodge_harmonic_ratio = cast<double>(o.hodge_harmonic_ratio);
  w.hodge_harmonic_forces = cast<double>(o.hodge_harmonic_forces);
  w.router_weights_final = cast<double>(o.router_weights_final);
  w.energy = cast<double>(o.energy);
  w.energy_var = double(o.energy_var);
  return w;
}

// A tensor of the other side's file, "output.<name>" or "<name>" (nullptr when it has neither).
const io::Tensor* find_other(const io::File& f, const std::string& name);

// The report as the table `cwm check` prints: a header, one row per tensor, the jump flips, the
// first departure and the verdict line.
std::string format_report(const CheckReport& r);

}  // namespace cwm::check
