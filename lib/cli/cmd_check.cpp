// cwm check: judges another implementation's rollout outputs against the oracle
// (check/check_rollout.hpp). Exit status 0 when they agree, 3 when they do not (1 for bad input,
// 2 for usage, as every subcommand), so CI can tell a disagreement from a broken invocation.
#include <iostream>

#include "check/check_rollout.hpp"
#include "cli/commands.hpp"
#include "cli/load_model.hpp"
#include "model/rollout_io.hpp"

namespace cwm::cli {

namespace {

constexpr int kDisagree = 3;

std::function<int()> add_check(CLI::App& app) {
  struct Opts {
    std::string weights, inputs, outputs, dtype = "float64", reference_version, config;
    bool stepwise = false;
  };
  auto o = std::make_shared<Opts>();
  auto* s = app.add_subcommand("check", "Judge another implementation's rollout outputs against the oracle (exit 0 agree, 3 disagree)");
  s->add_option("--weights", o->weights, "weights the other implementation ran (safetensors state dict); default: the shipped model");
  s->add_option("--inputs", o->inputs, "its inputs: input.z0, input.actions, input.rw0 and the injected input.noise [H,N,B,D]")
      ->required();
  s->add_option("--outputs", o->outputs, "its outputs under the reference names (output.* as in the golden files, or as cwm rollout writes); "
                "optionally trace.z, trace.p [H, S, B, D], its state after every sub-step, to name the sub-step where they part")
      ->required();
  s->add_option("--dtype", o->dtype, "the other implementation's dtype: float32 or float64")->capture_default_str();
  s->add_flag("--stepwise", o->stepwise, "restart every horizon step from the other side's z, p and router weights");
  s->add_option("--config", o->config, "model configuration JSON file (default: the weights' __metadata__.config)");
  add_reference_version_option(s, o->reference_version);
  return [o] {
    check::CheckOptions opts;
    opts.dtype = check::parse_other_dtype(o->dtype);
    opts.stepwise = o->stepwise;
    const CliModel cm = load_cli_model(o->weights, o->config, o->reference_version);
    const RolloutInputs in = read_rollout_inputs(io::read(o->inputs), cm.model.config(), o->inputs);
    const check::CheckReport r = check::check_rollout(cm.model, in, io::read(o->outputs), opts);
    std::cout << check::format_report(r);
    return r.pass ? 0 : kDisagree;
  };
}

const bool registered = register_command(140, add_check);
}  // namespace

}  // namespace cwm::cli
