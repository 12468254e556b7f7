// A simulation run, as `cwm simulate` and `cwm.simulate` do it: a splitting scheme with chosen
// sub-step variants on a field spec (the world model's weights when the spec names it), from the
// origin with thermal momenta or from a given state, returning the final state and the time- and
// ensemble-averaged second moments with the metadata the CLI writes.
//
// Two phases, so that a caller can release a lock between them: prepare_simulation() validates
// the options, reads the initial state and builds the field (it installs the `world-model`
// factory, which is not thread-safe); run_simulation() integrates and touches nothing shared.
// Every bad option or state is an InputError with the CLI's one-line message (flags named as the
// CLI names them); a diverging integration is a runtime_error.
#pragma once
#include <memory>
#include <optional>
#include <string>

#include "core/types.hpp"
#include "integrators/fields/field.hpp"
#include "random/noise.hpp"
#include "integrators/schemes/presets.hpp"
#include "integrators/schemes/stepper.hpp"
#include "io/safetensors.hpp"

namespace cwm {

// z and p [B, D] of an initial-state file (or of the arrays a caller passes as one); `what`
// names it in messages. Non-finite or empty states are an InputError.
struct InitialState {
  Mat<double> z, p;
};
InitialState read_initial_state(const io::File& f, const std::string& what);

// Every |z| < 1 (the Poincare ball), else an InputError naming the first particle outside.
void check_inside_ball(const Mat<double>& z, const std::string& what);

struct SimulateOptions {
  std::string scheme, rotation, drift, kick, metric = "poincare", factors, field, weights, noise = "philox";
  std::string reference_version;
  int dim = 0;
  double dt = 0, gamma = 1.0, temperature = 0.1, beta_curl = 1.0, min_length = 0.0;
  long steps = 0, particles = 0, burn_in = 0;
  uint64_t seed = 0;
  // The initial state: none (empty `init`) is the origin with thermal momenta (draw 0 of the
  // seed); else `init` is an initial-state file read by prepare_simulation, or, when init_tensors
  // holds the tensors z and p already (the Python module's arrays), the name they go by.
  std::string init;
  std::optional<io::File> init_tensors;
};

struct Simulation {
  SimulateOptions options;
  ResolvedScheme resolved;
  SchemeVariants variants;
  Metric metric = Metric::Poincare;
  StepParams params;
  std::unique_ptr<Field<double>> field;
  Mat<double> z, p;   // the initial state
  std::string note;   // a non-preset scheme whose letter totals are not 1 (empty otherwise)
};

Simulation prepare_simulation(SimulateOptions o);

// The tensors z, p [B, D], mean_z2, mean_p2 [D] and the metadata `cwm simulate --out` writes.
io::File run_simulation(Simulation& s);

}  // namespace cwm
