// Trajectories for parameter identification: produced by the library's Stepper<double> with known
// physical parameters at T_c = 0, optionally with Gaussian observation noise on the positions,
// and stored as a safetensors file (TRAJ) that `cwm identify --data` reads.
//
// TRAJ layout (all F64):
//   z0 [B, D], p0 [B, D]   the initial state, known exactly
//   z  [S, B, D]           observed positions after steps 1..S (with noise of s.d. noise_sigma)
//   z_clean, p [S, B, D]   noise-free positions and momenta after each step (for checking only)
//   __metadata__:  format = "cwm-trajectories/1", scheme (preset name or scheme string),
//                  field (the known force-field spec, "" for none; the drive alpha dU is added),
//                  dt, steps, particles, dim, noise_sigma, seed,
//                  truth = JSON {gamma, alpha, beta_curl, kick_weight}
// kick_weight in `truth` is the data scheme's total B weight (the data are made with the scheme
// as written). Initial state: z0 uniform in |z| < init_radius (ball_sampling.hpp, stream 0),
// p0 = init_momentum * N(0, I) (Philox call 2^32 + 1); noise draws are Philox call t, row b,
// column d with the noise seed = seed + 1.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "integrators/fits/physical_params.hpp"
#include "io/safetensors.hpp"

namespace cwm::fits {

struct TrajectorySetup {
  std::string scheme = "seed";
  std::string field = "harmonic:omega=3+rank2-curl:s=2";  // the known part of the force field
  int dim = 3;
  double dt = 0.05;
  int steps = 40;
  Index particles = 8;
  double init_radius = 0.5, init_momentum = 0.5;
  std::uint64_t seed = 0;
};

struct Trajectories {
  TrajectorySetup setup;
  PhysicalParams truth;
  double noise_sigma = 0;
  Mat<double> z0, p0;
  std::vector<Mat<double>> z, z_clean, p;  // steps entries [B, D]
};

// truth's kick_weight is ignored: it is the scheme's total B weight, and is set to it.
Trajectories simulate_trajectories(const TrajectorySetup& s, PhysicalParams truth, double noise_sigma);

// The same trajectories with new observation noise (z = z_clean + sigma xi, noise seed `seed`).
Trajectories with_noise(Trajectories t, double sigma, std::uint64_t seed);

io::File trajectories_file(const Trajectories& t);
Trajectories read_trajectories(const io::File& f, const std::string& what);

}  // namespace cwm::fits
