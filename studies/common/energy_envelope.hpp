// The energy envelope of a frictionless, noiseless run (the energy_drift study's measurement,
// shared with `cwm compare`).
//
// With gamma = 0, T_c = 0 and force = grad Phi, the Hamiltonian continuous model conserves
// H = Phi + 1/2 g_inv(z) |p|^2. energy_trace() runs n steps of a stepper built for that flow, takes
// the energy error |H(t) - H(0)| after every step (max over the batch), keeps its running maximum
// (the envelope) at log-spaced times, and fits the envelope's growth exponent: the least-squares
// slope of log10 envelope against log10 t over the last fit_decades decades (0 for a bounded
// error, 1/2 for a random walk, 1 for a linear drift), with its standard error.
#pragma once
#include <vector>

#include "common/codec.hpp"
#include "common/start_states.hpp"
#include "integrators/schemes/stepper.hpp"

namespace cwm::study {

// The design's g_inv(z) = (max(1 - |z|^2, 1e-6) / 2)^2 (the exact lambda^-2 inside the ball).
double g_inv(double r2);

// Steps 1..n at which to record: every step up to 10, then per_decade log-spaced, and n.
std::vector<long> record_steps(long n, int per_decade);

struct EnergyTrace {
  std::vector<long> step;  // the recorded steps
  // At the recorded steps: max and mean error of H, the envelope, the max error of
  // H_1.5 = 1.5 Phi + 1/2 g_inv |p|^2 (the seed step's system), max |z|.
  std::vector<double> err_max, err_mean, envelope, err15_max, r_max;
  double envelope_final = 0, growth = 0, r_max_all = 0;
  double growth_se = 0;  // standard error of the growth exponent (NaN with two fitted points)
  std::size_t growth_points = 0;
  CWM_CODEC_FIELDS(step, err_max, err_mean, envelope, err15_max, r_max, envelope_final, growth, r_max_all, growth_se,
                   growth_points)
};

// `stepper` must be frictionless and noiseless (gamma = 0, T_c = 0) with step h.
EnergyTrace energy_trace(Stepper<double>& stepper, const Field<double>& field, const Start& s, double h, long n,
                         int per_decade, double fit_decades);

}  // namespace cwm::study
