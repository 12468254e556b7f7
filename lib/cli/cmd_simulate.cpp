// cwm simulate: runs a splitting scheme with chosen sub-step variants on a field and writes the
// final state and the time- and ensemble-averaged second moments (safetensors).
// The run itself is integrators/simulate.hpp (shared with the Python module's cwm.simulate).
#include <iostream>

#include "cli/commands.hpp"
#include "cli/load_model.hpp"
#include "runs/simulate.hpp"
#include "integrators/substeps/variant_names.hpp"
#include "io/safetensors.hpp"

namespace cwm::cli {

namespace {

// The options are the library's (integrators/simulate.hpp) plus the output path.
struct SimulateOptions : cwm::SimulateOptions {
  std::string out;
};

int run_simulate(const SimulateOptions& o) {
  Simulation s = prepare_simulation(o);
  if (!s.note.empty()) std::cerr << "cwm: note: " << s.note << "\n";
  io::write_atomic(o.out, run_simulation(s));
  return 0;
}

std::function<int()> add_simulate(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  auto* s = app.add_subcommand("simulate", "Integrate particles with a splitting scheme in a force field");
  s->add_option("--scheme", o->scheme, "preset name or scheme string (see `cwm schemes`)")->required();
  s->add_option("--rotation", o->rotation, "R variant: " + variant_names<RotationVariant>() + " (default: the preset's)");
  s->add_option("--drift", o->drift, "A variant: " + variant_names<DriftVariant>() + " (default: the preset's)");
  s->add_option("--kick", o->kick, "B variant: " + variant_names<KickVariant>() + " (default: squashed)");
  s->add_option("--metric", o->metric, "metric: " + variant_names<Metric>() + " (default: poincare)");
  s->add_option("--metric-factors", o->factors,
                "metric factors: " + variant_names<MetricFactors>() + " (default: reference for seed, else exact)");
  s->add_option("--field", o->field, "field spec, e.g. hyperbolic-drive+rank2-curl:s=2 or world-model")->required();
  s->add_option("--weights", o->weights, "world-model weights (safetensors)");
  add_reference_version_option(s, o->reference_version);
  s->add_option("--dim", o->dim, "dimension D (default: from --init, the weights, or 16)");
  s->add_option("--dt", o->dt, "step h > 0")->required();
  s->add_option("--steps", o->steps, "number of steps")->required();
  s->add_option("--particles", o->particles, "number of particles B (required without --init)");
  s->add_option("--gamma", o->gamma, "friction (default 1)");
  s->add_option("--temperature", o->temperature, "T_c (default 0.1)");
  s->add_option("--beta-curl", o->beta_curl, "curl coupling beta (default 1)");
  s->add_option("--min-length", o->min_length, "CFL length l_min; > 0 enables the squashings (default 0)");
  s->add_option("--burn-in", o->burn_in, "steps left out of the moments (default 0)");
  s->add_option("--seed", o->seed, "seed of the Philox draws (default 0)");
  s->add_option("--noise", o->noise, "normal stream: philox or philox-ziggurat (default philox)");
  s->add_option("--init", o->init, "initial state: safetensors with z, p [B, D] (default: origin, thermal momenta)");
  s->add_option("--out", o->out, "output safetensors: z, p [B, D], mean_z2, mean_p2 [D]")->required();
  return [o] { return run_simulate(*o); };
}

const bool registered = register_command(200, add_simulate);
}  // namespace

}  // namespace cwm::cli
