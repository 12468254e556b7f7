// cwm identify: recover gamma, alpha, beta_curl (and the kick weight) from trajectories by a Ceres
// fit of Jet-differentiated rollouts (integrators/fits/identification.hpp). With --write-example
// it produces such a trajectory file instead (layout in integrators/fits/trajectories.hpp).
#include <cmath>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "integrators/fits/identification.hpp"
#include "io/atomic_file.hpp"

namespace cwm::cli {

namespace {

nlohmann::json params_json(const fits::PhysicalParams& p) {
  nlohmann::json j;
  for (fits::ParamId id : fits::kAllParams) j[fits::param_name(id)] = p[id];
  return j;
}

int write_example(const std::string& path, const fits::TrajectorySetup& s, const std::string& truth_text, double noise) {
  fits::PhysicalParams truth;
  truth[fits::ParamId::Gamma] = 0.8;
  truth[fits::ParamId::Alpha] = 0.35;
  truth[fits::ParamId::BetaCurl] = 1.3;
  fits::assign_params(truth, truth_text);
  const fits::Trajectories t = fits::simulate_trajectories(s, truth, noise);
  io::write_atomic(path, fits::trajectories_file(t));
  double rmax = 0;
  for (const Mat<double>& z : t.z_clean) rmax = std::max(rmax, z.rowwise().norm().maxCoeff());
  std::cout << "identify: wrote " << s.particles << " trajectories of " << s.steps << " steps (scheme " << s.scheme
            << ", dt " << s.dt << ", D " << s.dim << ", known field '" << s.field << "', noise " << noise
            << ", max |z| " << rmax << ") with truth " << params_json(t.truth).dump() << " to " << path << "\n";
  return 0;
}

std::function<int()> add_identify(CLI::App& app) {
  struct Opts {
    std::string data, scheme, params = "gamma,alpha,beta_curl", start, out;
    std::string example, truth;
    fits::TrajectorySetup setup;
    double noise = 0;
    int max_iterations = 200;
    bool scheme_given = false;
  };
  auto o = std::make_shared<Opts>();
  auto* s = app.add_subcommand("identify",
                               "Recover gamma, alpha, beta_curl, kick_weight from T_c = 0 trajectories by a Ceres fit "
                               "of rollouts; or write example trajectories (--write-example)");
  s->add_option("--data", o->data, "trajectory file (safetensors: z0, p0 [B,D], z [S,B,D]; see --write-example)");
  s->add_option("--scheme", o->scheme, "model scheme: preset or scheme string (default: the data's scheme)");
  s->add_option("--params", o->params, "parameters to fit, from gamma,alpha,beta_curl,kick_weight")->capture_default_str();
  s->add_option("--start", o->start, "start values, e.g. gamma=0.5,alpha=0.2 (default: gamma 0.5, alpha 0.2, "
                                     "beta_curl 0.5, kick_weight 1)");
  s->add_option("--max-iterations", o->max_iterations, "Levenberg-Marquardt iterations")->capture_default_str();
  s->add_option("--out", o->out, "result (JSON: estimates, truth, errors, standard errors, fit cost)");
  s->add_option("--write-example", o->example, "write example trajectories to this file and exit");
  s->add_option("--field", o->setup.field, "example: the known force field (the drive alpha dU is added)")
      ->capture_default_str();
  s->add_option("--truth", o->truth, "example: true values, e.g. gamma=0.8,alpha=0.35,beta_curl=1.3 (the kick weight "
                                     "is the scheme's)");
  s->add_option("--dim", o->setup.dim, "example: dimension")->capture_default_str();
  s->add_option("--dt", o->setup.dt, "example: step h")->capture_default_str();
  s->add_option("--steps", o->setup.steps, "example: steps per trajectory")->capture_default_str();
  s->add_option("--particles", o->setup.particles, "example: trajectories")->capture_default_str();
  s->add_option("--noise", o->noise, "example: s.d. of Gaussian noise added to the observed positions")
      ->capture_default_str();
  s->add_option("--seed", o->setup.seed, "example: Philox seed of initial states and noise")->capture_default_str();
  return [o, s] {
    if (!o->example.empty()) {
      if (!o->data.empty()) throw InputError("identify: --write-example and --data exclude each other");
      if (s->count("--scheme")) o->setup.scheme = o->scheme;
      return write_example(o->example, o->setup, o->truth, o->noise);
    }
    if (o->data.empty()) throw InputError("identify: --data is required (or --write-example to make data)");
    if (o->out.empty()) throw InputError("identify: --out is required");
    if (o->max_iterations < 1) throw InputError("identify: --max-iterations must be >= 1");
    const fits::Trajectories data = fits::read_trajectories(io::read(o->data), o->data);
    fits::IdentifyOptions opt;
    opt.scheme = o->scheme;
    opt.fit = fits::parse_param_list(o->params);
    opt.max_iterations = o->max_iterations;
    fits::assign_params(opt.start, o->start);
    if (!o->start.empty())
      for (const std::string& item : {std::string("gamma"), std::string("alpha"), std::string("beta_curl"),
                                      std::string("kick_weight")})
        if (("," + o->start).find("," + item + "=") != std::string::npos) opt.start_given.push_back(fits::parse_param_name(item));
    const fits::IdentifyResult r = fits::identify(data, opt);

    nlohmann::json j = {{"data", o->data},
                        {"scheme", r.scheme},
                        {"data_scheme", data.setup.scheme},
                        {"noise_sigma", data.noise_sigma},
                        {"estimate", params_json(r.estimate)},
                        {"truth", params_json(r.truth)},
                        {"start", params_json(r.start)},
                        {"identifiable", r.identifiable},
                        {"rms_position_error", r.rms_position_error},
                        {"initial_cost", r.initial_cost},
                        {"final_cost", r.final_cost},
                        {"iterations", r.iterations},
                        {"converged", r.converged},
                        {"termination", r.termination}};
    j["fitted"] = nlohmann::json::array();
    for (fits::ParamId id : r.fitted) {
      const std::string n = fits::param_name(id);
      j["fitted"].push_back(n);
      j["error"][n] = r.estimate[id] - r.truth[id];
      const double se = r.std_error[size_t(id)];
      j["std_error"][n] = std::isfinite(se) ? nlohmann::json(se) : nlohmann::json(nullptr);
    }
    io::write_file_atomic(o->out, j.dump(2) + "\n");
    std::cout << std::setprecision(10) << "identify: scheme " << r.scheme << " on " << o->data << " ("
              << data.setup.particles << " x " << data.setup.steps << " steps, noise " << data.noise_sigma << ")\n";
    for (fits::ParamId id : r.fitted)
      std::cout << "  " << std::left << std::setw(12) << fits::param_name(id) << std::right << " estimate "
                << r.estimate[id] << "  truth " << r.truth[id] << "  error " << r.estimate[id] - r.truth[id]
                << "  std error " << r.std_error[size_t(id)] << "\n";
    std::cout << "  rms position error " << r.rms_position_error << ", " << r.iterations << " iterations"
              << (r.identifiable ? "" : ", NOT identifiable (rank-deficient Jacobian)") << "\n  written to " << o->out
              << "\n";
    return 0;
  };
}

const bool registered = register_command(310, add_identify);
}  // namespace

}  // namespace cwm::cli
