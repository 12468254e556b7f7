// Strong error of a splitting against SUNDIALS solutions of its continuous model (the
// convergence study's measurement, shared with `cwm compare`).
//
// At T_c = 0 a scheme is a deterministic one-step map; run_halvings() takes it to t_end with
// h = 2^-k for k = k_min .. k_max from one batch of start states, and solve_strong_reference()
// solves the continuous model (integrators/reference/continuous_model.hpp) with cvode-adams and,
// to measure the reference's own accuracy (its floor), with arkode-erk. The error at h is the
// largest Euclidean distance |z_h - z_ref| over the batch (strong_error()).
#pragma once
#include <string>
#include <vector>

#include "common/start_states.hpp"
#include "core/types.hpp"
#include "integrators/fields/field.hpp"
#include "integrators/reference/continuous_model.hpp"
#include "integrators/schemes/presets.hpp"

namespace cwm::study {

// A continuous model (stated or Hamiltonian) with force and control scaled by force_scale (1.5:
// the system the seed step's 1.5 h of kick per step is consistent with) and with the given
// friction or none (a scheme without an O step integrates the frictionless system).
struct ContinuousSystem {
  std::string name;  // "hamiltonian", "stated-force1.5", "hamiltonian-frictionless", ...
  reference::ModelKind kind;
  double force_scale;
  bool frictionless;
};

// A field with force, control and phi multiplied by s and the curl unchanged.
class ScaledField final : public ForwardingField<double> {
 public:
  ScaledField(const Field<double>& f, double s) : ForwardingField<double>(f), s_(s) {}
  void evaluate(const Mat<double>& z, FieldValues<double>& out) const override;
  std::string name() const override;

 private:
  double s_;
};

struct StrongReference {
  Mat<double> z, p;             // at t_end
  double floor = 0;             // max |z| difference between cvode-adams and arkode-erk
  double r_min = 1, r_max = 0;  // radius range of the reference trajectory (sampled)
  long rhs_evals = 0;
};

StrongReference solve_strong_reference(const Field<double>& base, const ContinuousSystem& sys, double gamma,
                                       double beta, const Start& s, double t_end, double rtol, double atol);

// The scheme's states at t_end for h = 2^-k, k = k_min .. k_max, and what each run cost: field
// evaluations (force and curl, Stepper's counters) and the CPU time of this thread.
struct HalvingRuns {
  std::vector<Mat<double>> z, p;  // one per k
  std::vector<long> steps, force_evals, curl_evals;
  std::vector<double> cpu_seconds;  // measured (thread CPU clock): differs from run to run
};

HalvingRuns run_halvings(const Scheme& scheme, const SchemeVariants& variants, const Field<double>& field,
                         double gamma, double beta, const Start& s, double t_end, int k_min, int k_max);

// max_b |z_b - z_ref,b|.
double strong_error(const Mat<double>& z, const Mat<double>& z_ref);

}  // namespace cwm::study
