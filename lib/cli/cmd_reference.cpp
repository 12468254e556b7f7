// cwm reference: the continuous-time reference solution (SUNDIALS or Boost.Odeint) of the
// `stated` or `hamiltonian` model at T_c = 0 from an initial state, written as safetensors.
// The run itself is integrators/reference/reference_run.hpp (shared with cwm.reference in Python).
#include "cli/commands.hpp"
#include "cli/load_model.hpp"
#include "integrators/reference/reference_run.hpp"
#include "io/safetensors.hpp"

namespace cwm::cli {

namespace {

// The options are the library's (integrators/reference/reference_run.hpp) plus the output path.
struct ReferenceOptions : reference::ReferenceOptions {
  std::string out;
};

int run_reference(const ReferenceOptions& o) {
  io::write_atomic(o.out, reference::run_reference(reference::prepare_reference(o)));
  return 0;
}

std::function<int()> add_reference(CLI::App& app) {
  auto o = std::make_shared<ReferenceOptions>();
  auto* s = app.add_subcommand("reference", "Reference solution of a continuous model (T_c = 0) by an adaptive ODE solver");
  s->add_option("--model", o->model, "stated or hamiltonian")->required();
  s->add_option("--solver", o->solver, "cvode-adams, cvode-bdf, arkode-erk, odeint-rk78, odeint-bs")->required();
  s->add_option("--field", o->field, "field spec (see `cwm simulate --help`)")->required();
  s->add_option("--weights", o->weights, "world-model weights (safetensors)");
  add_reference_version_option(s, o->reference_version);
  s->add_option("--metric", o->metric, "poincare or flat (default: poincare; exact factors)");
  s->add_option("--gamma", o->gamma, "friction (default 0)");
  s->add_option("--beta-curl", o->beta_curl, "curl coupling beta (default 1)");
  s->add_option("--t-end", o->t_end, "end time > 0")->required();
  s->add_option("--rtol", o->rtol, "relative tolerance (default 1e-10)");
  s->add_option("--atol", o->atol, "absolute tolerance (default 1e-10)");
  s->add_option("--init", o->init, "initial state: safetensors with z, p [B, D]")->required();
  s->add_option("--out", o->out, "output safetensors: z, p [B, D] at t-end")->required();
  return [o] { return run_reference(*o); };
}

const bool registered = register_command(210, add_reference);
}  // namespace

}  // namespace cwm::cli
