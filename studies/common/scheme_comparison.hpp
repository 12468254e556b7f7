// The measurements of `cwm compare`: one scheme on one field, every number the studies compute,
// with its uncertainty and a verdict that says when the number means nothing.
//
//   strong order   convergence's measurement (strong_error.hpp): errors at t_end for h = 2^-k
//                  against SUNDIALS solutions of the chosen continuous model (with the friction,
//                  or frictionless for a scheme without an O step), the least-squares order over
//                  the asymptotic window (fit.hpp) with its standard error, the halving orders and
//                  the error constant C in e = C h^order
//   energy         energy_drift's envelope and growth exponent at gamma = 0 (energy_envelope.hpp)
//   sampling       sampling's flat harmonic oscillator (flat_oscillator.hpp) at the chosen h: the
//                  bias of <x^2> and the kinetic and configurational temperatures, each a mean
//                  over independent replicas with its 95 % Student-t interval
//   stability      the largest stable h on the field (stability_scan.hpp)
//   cost           field evaluations per step (the stepper's counters) and CPU ns per
//                  particle-step (thread CPU clock over the strong-error runs: a measurement)
// Everything but the CPU times is a function of (schemes, field, settings, seed): the seeds are
// per item (derive_seed), so the thread count changes no number.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/energy_envelope.hpp"
#include "common/fit.hpp"
#include "common/scheme_options.hpp"
#include "common/stability_scan.hpp"
#include "common/uncertainty.hpp"
#include "integrators/fields/field.hpp"
#include "integrators/reference/continuous_model.hpp"
#include "integrators/schemes/presets.hpp"

namespace cwm::study {

struct CompareSettings {
  reference::ModelKind model = reference::ModelKind::hamiltonian;
  double gamma = 1.0, beta_curl = 1.0;
  // Strong order (the convergence study's analytic-field settings).
  int batch = 8;
  double r_min = 0.2, r_max = 0.5, speed = 0.4;
  double t_end = 1.0;
  int k_min = 2, k_max = 10;
  double rtol = 1e-12, atol = 1e-13;
  double fit_h_max = 0.0625, fit_floor_factor = 30;
  // Energy (gamma = 0, T = 0).
  double energy_h = 0.05;
  long energy_steps = 20000;
  int per_decade = 10;
  double fit_decades = 2;
  // Sampling: flat oscillator Phi = 1/2 omega^2 x^2 at temperature kT, friction sampling_gamma.
  double h = 0.1;
  double omega = 1.0, kT = 1.0, sampling_gamma = 1.0;
  int replicas = 16, sampling_batch = 64;
  long burn = 1000, steps = 20000;
  // Stability.
  double stab_h_min = 1.0 / 64, stab_h_max = 8.0, stab_t = 20.0;
  int bisections = 6;

  nlohmann::json json() const;
};

struct StrongResult {
  std::string system;  // the continuous model compared with
  std::vector<double> h, error, halving, cpu_seconds;
  std::vector<long> steps, field_evals;  // field_evals: force + curl evaluations of the whole run
  double floor = 0;                      // the reference's own accuracy
  LineFit fit{};                         // over the window
  double window_h_min = 0, window_h_max = 0;
  double constant = 0;                   // C of e = C h^order over the window (geometric mean)
  std::string verdict;                   // "order 2.00 ± 0.01", "inconsistent: error does not fall", ...
  bool consistent = false;
};

struct SamplingResult {
  MeanInterval x2_bias, kinetic_T, config_T;
  double x2_exact = 0;
  bool stable = false;
  std::string verdict;
};

struct SchemeComparison {
  ComparedScheme scheme;
  StrongResult strong;
  EnergyTrace energy;
  std::string energy_verdict;
  SamplingResult sampling;
  StabilityScan stability;
  std::string stability_verdict;
  double force_evals_per_step = 0, curl_evals_per_step = 0;
  double cpu_ns_per_particle_step = 0;  // measured
};

std::vector<SchemeComparison> compare_schemes(const std::vector<ComparedScheme>& schemes, const Field<double>& field,
                                              const CompareSettings& settings, std::uint64_t seed, int threads);

}  // namespace cwm::study
