// Stress near the boundary of the ball (issue 18 part 3): rollouts of the shipped models
// (results/model/models.json) and of fresh `cwm init`-style ones, from starts up to |z| = 0.999,
// with large actions and extreme router weights (one-hot, near-zero, very unequal), under every
// scheme preset with every combination of the sub-step variants the world-model rollout takes
// (rotation x drift x kick x metric factors). Every output must be finite
// (model/rollout_finite.hpp, the check `cwm rollout` and the Python module make) and every
// position strictly inside the ball.
//
//   boundary_stress --rollouts N [--seed S] [--horizon H] [--defaults-only]
//
// A rollout is one trajectory (one row of a batch). The rollouts are spread evenly over
// (model, preset, variants); --defaults-only keeps each preset's default variants (the quick size
// ctest runs). Prints a summary; exit status 1 if a position left the ball, or if an output was
// non-finite under a preset's own variants. A non-finite output under another variant combination
// (e.g. the `naive` rotation, which grows |p| by design, with the unsquashed `plain` kick) must be
// stopped by the named error, which it is by construction of require_finite_rollout; those cells
// are listed and counted, not failed: they are the variants' documented limits, not silent NaNs.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "random/noise.hpp"
#include "integrators/schemes/presets.hpp"
#include "integrators/substeps/variant_names.hpp"
#include "io/text_file.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "model/rollout_finite.hpp"

namespace cwm {
namespace {

struct NamedModel {
  std::string name;
  WorldModel<double> model;
};

// The shipped models, then fresh initialisations of the configurations whose code paths differ:
// V1 and V2, no curl (use_boris false), no jump, the risk-adaptive metric, a cold unsquashed one.
std::vector<NamedModel> stress_models(std::uint64_t seed) {
  std::vector<NamedModel> out;
  const std::string dir = std::string(CWM_SOURCE_DIR) + "/results/model/";
  const nlohmann::json list = nlohmann::json::parse(read_text_file(dir + "models.json"));
  for (const auto& m : list.at("models"))
    out.push_back({m.at("name").get<std::string>(), load_world_model(dir + m.at("weights").get<std::string>())});
  const std::vector<std::pair<std::string, nlohmann::json>> fresh = {
      {"fresh-v1", {{"d_model", 32}}},
      {"fresh-v2", {{"d_model", 32}, {"control_dim", 4}}},
      {"fresh-no-curl", {{"d_model", 32}, {"use_boris", false}}},
      {"fresh-no-jump", {{"d_model", 32}, {"use_jump", false}}},
      {"fresh-risk-metric", {{"d_model", 32}, {"risk_metric_alpha", 0.5}}},
      // Two refinement steps, no thermostat, no CFL squashing. (One refinement step is not
      // stressed: the reference's unbiased energy variance over one sub-step is 0/0, which
      // `cwm rollout` reports by name, tests/robust/rollout_non_finite_test.cpp.)
      {"fresh-n2-cold", {{"d_model", 32}, {"n_refine_steps", 2}, {"T_c", 0.0}, {"min_length", 0.0}}},
  };
  for (size_t i = 0; i < fresh.size(); ++i) {
    const ModelConfig c = parse_config(fresh[i].second);
    out.push_back({fresh[i].first, WorldModel<double>(c, init_params(c, seed + i))});
  }
  return out;
}

struct Combo {
  const SchemePreset* preset;
  SchemeVariants variants;
};

std::vector<Combo> stress_combos(bool defaults_only) {
  std::vector<Combo> out;
  for (const SchemePreset& p : scheme_presets()) {
    if (defaults_only) {
      out.push_back({&p, p.variants});
      continue;
    }
    for (RotationVariant r : variant_values<RotationVariant>())
      for (DriftVariant d : variant_values<DriftVariant>())
        for (KickVariant k : variant_values<KickVariant>())
          for (MetricFactors f : variant_values<MetricFactors>()) out.push_back({&p, SchemeVariants{r, d, k, f}});
  }
  return out;
}

// A uniform draw in [0, 1) from a standard normal one (the recipe of model/sample_inputs.hpp).
double uniform(double normal) { return 0.5 * std::erfc(-normal / std::sqrt(2.0)); }

struct Inputs {
  Mat<double> z0, actions, rw0;
};

// Row b of a batch: kind b % 4 of start radius (exactly 0.999, in [0.99, 0.999], in [0, 0.999],
// along a coordinate axis at 0.999), action scale 10^(b % 5) (1 .. 10^4) and router weights
// kind b % 5 (one-hot, all near zero but one, very unequal 10^-3j, uniform, softmax(2 xi)).
Inputs extreme_inputs(const ModelConfig& c, Index B, Index H, std::uint64_t seed) {
  const Index D = c.latent_dim, K = c.num_charts, A = c.action_width();
  PhiloxNoise<double> noise(seed);
  Inputs in{Mat<double>(B, D), Mat<double>(B, H * A), Mat<double>(B, K)};
  Mat<double> u(B, 2), r(B, K);
  noise.normal(in.z0), noise.normal(in.actions), noise.normal(u), noise.normal(r);
  for (Index b = 0; b < B; ++b) {
    double radius = 0.999;
    switch (b % 4) {
      case 1: radius = 0.99 + 0.009 * uniform(u(b, 0)); break;
      case 2: radius = 0.999 * uniform(u(b, 0)); break;
      case 3: in.z0.row(b).setZero(), in.z0(b, b % D) = 1.0; break;
      default: break;
    }
    in.z0.row(b) *= radius / std::max(in.z0.row(b).norm(), 1e-300);
    in.actions.row(b) *= std::pow(10.0, double(b % 5));
    const Index hot = Index(uniform(u(b, 1)) * double(K)) % K;
    switch (b % 5) {
      case 0: in.rw0.row(b).setZero(), in.rw0(b, hot) = 1.0; break;
      case 1: in.rw0.row(b).setConstant(1e-12), in.rw0(b, hot) = 1.0 - 1e-12 * double(K - 1); break;
      case 2:
        for (Index k = 0; k < K; ++k) in.rw0(b, k) = std::pow(10.0, -3.0 * double((k + hot) % K));
        break;
      case 3: in.rw0.row(b).setConstant(1.0 / double(K)); break;
      default:
        in.rw0.row(b) = (2.0 * r.row(b)).array().exp();
        break;
    }
    in.rw0.row(b) /= in.rw0.row(b).sum();
  }
  return in;
}

struct Tally {
  long rollouts = 0, combos = 0, rejected = 0, non_finite = 0, non_finite_variant = 0, outside = 0;
  double worst_r = 0;
};

void run_combo(const NamedModel& nm, const Combo& combo, Index B, Index H, std::uint64_t seed, Tally& t) {
  const WorldModel<double>& m = nm.model;
  StepParams par = reference_step_params(m);
  apply_variants(par, combo.variants);
  const Inputs in = extreme_inputs(m.config(), B, H, seed);
  PhiloxNoise<double> noise(seed ^ 0x7374726573730000ull);
  const std::string what = nm.name + " " + combo.preset->name + " rotation " + to_string(combo.variants.rotation) +
                           " drift " + to_string(combo.variants.drift) + " kick " + to_string(combo.variants.kick) +
                           " factors " + to_string(combo.variants.factors);
  RolloutOutput<double> o;
  try {
    o = rollout(m, in.z0, in.actions, in.rw0, noise, combo.preset->scheme(), par);
  } catch (const InputError& e) {  // a combination the rollout does not accept, refused by name
    if (t.rejected++ < 5) std::printf("not accepted  %s: %s\n", what.c_str(), e.what());
    return;
  } catch (const std::invalid_argument& e) {  // e.g. the risk-adaptive metric on the flat metric
    if (t.rejected++ < 5) std::printf("not accepted  %s: %s\n", what.c_str(), e.what());
    return;
  }
  t.rollouts += B, t.combos += 1;
  try {
    require_finite_rollout(o);
  } catch (const NonFiniteRolloutError& e) {
    const SchemeVariants& v = combo.variants;
    const SchemeVariants& own = combo.preset->variants;
    const bool preset_own = v.rotation == own.rotation && v.drift == own.drift && v.kick == own.kick &&
                            v.factors == own.factors;
    if (preset_own) {
      if (t.non_finite++ < 20) std::printf("NON-FINITE  %s: %s\n", what.c_str(), e.what());
    } else if (t.non_finite_variant++ < 20) {
      std::printf("named error (variant limit)  %s: %s\n", what.c_str(), e.what());
    }
  }
  const Index D = m.config().latent_dim;
  for (Index b = 0; b < B; ++b)
    for (Index s = 0; s < H; ++s) {
      const double r = o.z_trajectory.block(b, s * D, 1, D).norm();
      if (std::isfinite(r)) t.worst_r = std::max(t.worst_r, r);
      if (std::isfinite(r) && !(r < 1.0) && t.outside++ < 20)
        std::printf("OUTSIDE  %s: |z| = %.17g at b=%ld t=%ld\n", what.c_str(), r, long(b), long(s));
    }
}

}  // namespace
}  // namespace cwm

int main(int argc, char** argv) {
  CLI::App app{"Rollouts near the boundary of the ball with extreme inputs: every output finite, every position inside"};
  long rollouts = 1000;
  std::uint64_t seed = 18;
  long horizon = 8;
  bool defaults_only = false;
  app.add_option("--rollouts", rollouts, "rollouts (trajectories) in all")->capture_default_str();
  app.add_option("--seed", seed, "seed of the inputs, the thermostat and the fresh models")->capture_default_str();
  app.add_option("--horizon", horizon, "horizon steps H of every rollout")->capture_default_str();
  app.add_flag("--defaults-only", defaults_only, "each preset with its default variants only");
  CLI11_PARSE(app, argc, argv);
  using namespace cwm;
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<NamedModel> models = stress_models(seed);
    const std::vector<Combo> combos = stress_combos(defaults_only);
    const long cells = long(models.size() * combos.size());
    const Index B = std::max<long>(1, (rollouts + cells - 1) / cells);
    Tally t;
    for (size_t i = 0; i < models.size(); ++i)
      for (size_t j = 0; j < combos.size(); ++j)
        run_combo(models[i], combos[j], B, horizon, seed * 1000003ull + i * combos.size() + j, t);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("boundary_stress: %ld rollouts (H = %ld) in %ld (model, scheme, variants) cells of %zu models x %zu "
                "combinations (%ld cells not accepted by the rollout); worst |z| = %.17g; non-finite outputs under a "
                "preset's own variants in %ld cells; stopped by the named error under other variants in %ld cells; "
                "positions outside the ball: %ld; %.1f s\n",
                t.rollouts, horizon, t.combos, models.size(), combos.size(), t.rejected, t.worst_r, t.non_finite,
                t.non_finite_variant, t.outside, seconds);
    return t.non_finite == 0 && t.outside == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "boundary_stress: %s\n", e.what());
    return 2;
  }
}
