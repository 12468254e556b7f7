// operating_point: what the deployed step computes at the world model's own operating point
// (issue 14 item 2), on every model of results/model/models.json.
//
// The operating point. Each model's own beta_curl, min_length l = 0.03 and h = 0.01 (its
// config), squashing on, the reference step exactly as deployed: scheme B/2 R B/2 A/2 O A/2 B/2,
// rotation boris-reference, seed drift, squashed kick, the reference's factors and epsilons
// (StepParams from reference_step_params, the rollout's). Two things are held fixed so that a
// continuous limit can exist at all: the temperature is zero (T_c = 0: the thermostat's noise is
// off, its friction exp(-gamma h) is kept; the continuous limit is the deterministic one), and the
// chart weights and the action are held fixed along a trajectory (jumps off, as in Phase 2).
//
// Start states, as the model sees them: frames of the models' own training data. The data are
// regenerated in-process with the teacher and options of scripts/train-default-model.sh (the
// summary records whether their fingerprint is the one the model's training metadata holds), a
// fixed Philox-seeded choice of `batch` frames (s, t), t < T-1, gives z0 = z_all[s, t], the
// router weights rw_all[s, t] and the action a_t; the momentum is the model's own
// momentum_init(z0), as the rollout starts.
//
// The continuous model. The seed drift leaves p unchanged and moves z along g p (the convergence
// study: a consistent seed step converges to the `stated` model), so the reference is
//   dz/dt = g p,  dp/dt = -(force - control) - gamma p + beta g F p,  g = ((1 - |z|^2) / 2)^2,
// the design's equation with the model's learned heads, solved by SUNDIALS CVODE (Adams) at
// tight tolerances; its accuracy is the largest difference between the solutions at (rtol, atol)
// and at half those tolerances.
//
// The departures (REFERENCE.md 7), each a named switch of the step:
//   squash-kick   the CFL squashing psi_{F_max} of the kick (F_max = 2 gamma l / h vs none)
//   squash-drift  the CFL squashing psi_{V_alg} of the drift velocity (V_alg = l / h vs none)
//              Both vanish as h -> 0 at fixed l, but only at first order; switched off together
//              they are the step at min_length 0 (the thermostat's cap cf_max, the third constant
//              of l, scales only the noise, which is off at T_c = 0). Kept apart so that the
//              one-step error can be pinned on one of them: kick squashing only, drift squashing
//              only, both (deployed) and none (table_squashing.csv).
//   kick1.5    the seed scheme's 1.5 h of kick per step vs the consistent kick B/4 R B/4 A/2 O A/2 B/2
//              (the same Boris push, its two half kicks halved, so that B totals 1)
//   eps        the reference's epsilons and clamps (Mobius epsilon 1e-5, the conformal-factor
//              clamps) vs the exact factors
//   boris-ref  the reference's Boris factor 2 / (1 + sum T^2) vs exp(2T), the exact flow of the
//              rotation sub-problem
// Every departure is switched off alone and cumulatively in that order; what remains with all of
// them off is the splitting error of the seed splitting itself (its drift included).
//
// Measured: the error d(z_h(t), z_ref(t)) (hyperbolic distance, the geodesic loss's metric) after
// one step, one frame (n_refine_steps steps), the rollout's horizon (8 frames) and a longer
// horizon, for every configuration; the error vs h at fixed l for h around 0.01 with least-squares
// orders and standard errors (studies/common/fit.hpp); and, along the deployed trajectories, the
// curl instruments of every R sub-step (train/curl_instruments.hpp: |T| = |(h/2) beta lambda^-2 F|_F,
// turn angle, |p+|/|p-|) and how far the squashings scale the kick and the drift velocity.
// Whether the trained dynamics approximate a continuous system at this operating point is read off |T| (>> 1: the rotation per step has no continuous meaning) and
// whether the error vs h is in an asymptotic regime (consecutive halving orders agree).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <iostream>
#include <map>
#include <set>

#include "common/config_table.hpp"
#include "common/csv.hpp"
#include "common/distributed_for.hpp"
#include "common/figure.hpp"
#include "common/fit.hpp"
#include "common/output_dir.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "common/rank_session.hpp"
#include "common/study_cli.hpp"
#include "common/study_models.hpp"
#include "common/summary.hpp"
#include "random/philox.hpp"
#include "data/teacher.hpp"
#include "integrators/fields/field_spec.hpp"
#include "integrators/schemes/integrate.hpp"
#include "random/noise.hpp"
#include "integrators/reference/continuous_model.hpp"
#include "integrators/reference/solvers.hpp"
#include "io/safetensors.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "train/checkpoint.hpp"
#include "train/curl_instruments.hpp"
#include "train/quantile.hpp"

namespace {

using namespace cwm;
using namespace cwm::study;
namespace fs = std::filesystem;
namespace ref = cwm::reference;

// ---- configuration ----

struct Config {
  std::string models = "all";
  int batch = 16;                 // start states per model
  int horizon = 8;                // frames of the rollout's horizon (the data's 9 frames)
  int long_multiple = 4;          // the long horizon, in rollout horizons
  // The h sweep at fixed l: around the models' 0.01, and two halvings below the window so that
  // where the curve goes as h -> 0 (the 1.5 h kick's plateau, the Mobius epsilon's 1/h) shows.
  std::vector<double> hs = {0.000625, 0.00125, 0.0025, 0.005, 0.01, 0.02, 0.04};
  double fit_h_min = 0.0025, fit_h_max = 0.04;  // the window of the least-squares orders
  double rtol = 1e-10, atol = 1e-12;  // reference tolerances (checked against half of each)
  double asymptotic_tol = 0.25;   // consecutive halving orders within this: asymptotic
  std::string consistent_kick = "B/4 R B/4 A/2 O A/2 B/2";
  // The teacher and options of scripts/train-default-model.sh (the models' training data).
  std::string teacher = "hyperbolic-drive:alpha=0.5+harmonic:omega=2+multiplane-curl:s=2";
  long data_sequences = 4096, data_length = 9;
  std::uint64_t data_seed = 20260517;
  double jump_probability = 0.01, center_radius = 0.5, start_spread = 0.1, velocity_scale = 1, control_gain = 2,
         action_correlation = 0.8, router_temperature = 0.25;

  ConfigTable table() {
    return ConfigTable()
        .models("models", models)
        .option("batch", batch, "start states (data frames) per model", CLI::PositiveNumber)
        .value("horizon", horizon)
        .option("long_multiple", long_multiple, "the long horizon in rollout horizons", CLI::PositiveNumber)
        .value("hs", hs)
        .value("fit_h_min", fit_h_min)
        .value("fit_h_max", fit_h_max)
        .option("rtol", rtol, "relative tolerance of the references", CLI::PositiveNumber)
        .option("atol", atol, "absolute tolerance of the references", CLI::PositiveNumber)
        .value("asymptotic_tol", asymptotic_tol)
        .value("consistent_kick", consistent_kick)
        .constant("reference_solver", "cvode-adams")
        .constant("reference_model", "stated")
        .constant("T_c", 0.0)
        .value("teacher", teacher)
        .value("data_sequences", data_sequences)
        .value("data_length", data_length)
        .value("data_seed", data_seed)
        .value("jump_probability", jump_probability)
        .value("center_radius", center_radius)
        .value("start_spread", start_spread)
        .value("velocity_scale", velocity_scale)
        .value("control_gain", control_gain)
        .value("action_correlation", action_correlation)
        .value("router_temperature", router_temperature);
  }
};

// ---- the departures and the step configurations ----

enum Departure { kSquashKick, kSquashDrift, kKick, kEps, kBoris, kDepartures };
const char* const kDepartureNames[kDepartures] = {"squash-kick", "squash-drift", "kick1.5", "eps", "boris-ref"};
const char* const kDepartureDocs[kDepartures] = {"kick squashing (F_max vs none)", "drift squashing (V_alg vs none)",
                                                  "1.5 h kick (vs h)", "reference epsilons (vs exact factors)",
                                                  "Boris factor (vs exp(2T))"};

// Which departures a configuration keeps (bit i: departure i kept).
struct StepConfig {
  unsigned kept = (1u << kDepartures) - 1;
  bool keeps(Departure d) const { return kept >> d & 1u; }
  std::string name() const {
    if (kept == (1u << kDepartures) - 1) return "deployed";
    std::string s = "off:";
    for (int d = 0; d < kDepartures; ++d)
      if (!keeps(Departure(d))) {
        if (s.size() > 4) s += '+';
        s += kDepartureNames[d];
      }
    return s;
  }
};

// Deployed, each departure off alone, then off cumulatively (in Departure order): 10 configurations.
std::vector<StepConfig> step_configs() {
  const unsigned all = (1u << kDepartures) - 1;
  std::vector<StepConfig> out = {{all}};
  for (int d = 0; d < kDepartures; ++d) out.push_back({all & ~(1u << d)});
  for (int d = 1; d < kDepartures; ++d) out.push_back({all >> (d + 1) << (d + 1)});
  return out;  // {all}, 5 singles, then off:both squashings, +kick, +eps, all off
}
const std::vector<StepConfig> kConfigs = step_configs();
const StepConfig kDeployed = kConfigs.front();
const StepConfig kSplitting = kConfigs.back();
// Both squashings off (the step at min_length 0): the first cumulative configuration.
const StepConfig kSquashOff{kDeployed.kept & ~((1u << kSquashKick) | (1u << kSquashDrift))};
// The four squashing settings, everything else as deployed: both (deployed), kick only, drift
// only, none.
struct SquashSetting {
  StepConfig sc;
  const char* name;  // table label
  const char* key;   // summary-key part
};
const SquashSetting kSquashSettings[] = {{kDeployed, "both (deployed)", "both"},
                                         {{kDeployed.kept & ~(1u << kSquashDrift)}, "kick only", "kick_only"},
                                         {{kDeployed.kept & ~(1u << kSquashKick)}, "drift only", "drift_only"},
                                         {kSquashOff, "none", "none"}};

// The cumulative chain: deployed, off:squash-kick, off:squash-kick+squash-drift, ..., all off.
std::vector<StepConfig> cumulative_chain() {
  std::vector<StepConfig> chain = {kDeployed, kConfigs[1]};  // deployed, the first departure off
  for (size_t i = 1 + kDepartures; i < kConfigs.size(); ++i) chain.push_back(kConfigs[i]);
  return chain;
}

// The step of configuration `sc` at step h: the rollout's StepParams at zero temperature.
StepParams params_for(const ModelConfig& c, double h, StepConfig sc) {
  ModelConfig at = c;
  at.dt = h;
  StepParams p = reference_step_params(at);  // the squashing constants from the model's T_c, as deployed
  if (!sc.keeps(kSquashKick)) p.F_max = 0;   // 0: no squashing (integrators/stepper.hpp)
  if (!sc.keeps(kSquashDrift)) p.V_alg = 0;
  p.T_c = 0;                                 // zero temperature: c2 = 0, the friction stays
  p.factors = sc.keeps(kEps) ? MetricFactors::Reference : MetricFactors::Exact;
  p.rotation = sc.keeps(kBoris) ? RotationVariant::BorisReference : RotationVariant::Exp;
  return p;
}

// ---- start states ----

struct Starts {
  Mat<double> z0, p0, rw, a;
  std::string fingerprint;  // of the regenerated training data
};

Starts data_starts(const WorldModel<double>& m, const Config& cfg, std::uint64_t seed) {
  const ModelConfig& c = m.config();
  data::TeacherOptions o;
  o.sequences = cfg.data_sequences, o.length = cfg.data_length, o.seed = cfg.data_seed;
  o.substeps = c.n_refine_steps;
  o.jump_probability = cfg.jump_probability, o.center_radius = cfg.center_radius, o.start_spread = cfg.start_spread;
  o.velocity_scale = cfg.velocity_scale, o.control_gain = cfg.control_gain;
  o.action_correlation = cfg.action_correlation, o.router_temperature = cfg.router_temperature;
  const auto field = fields::make_field<double>(cfg.teacher, c.latent_dim);
  const data::LatentDataset ds = data::generate_teacher_data(*field, c, data::step_params_of(c), o);
  const Index frames = ds.S * (ds.T - 1), D = ds.D, K = ds.K, A = ds.A;
  if (cfg.batch > frames) throw InputError("operating_point: --batch exceeds the data's " + std::to_string(frames) + " frames");
  Starts s{Mat<double>(cfg.batch, D), {}, Mat<double>(cfg.batch, K), Mat<double>(cfg.batch, A),
           train::dataset_fingerprint(ds)};
  std::set<Index> used;
  for (std::uint64_t i = 0; Index(used.size()) < cfg.batch; ++i) {
    const Index f = Index(data::philox_bits(seed, 0, i, 0) % std::uint64_t(frames));
    if (!used.insert(f).second) continue;
    const Index b = Index(used.size()) - 1, q = f / (ds.T - 1), t = f % (ds.T - 1);
    s.z0.row(b) = ds.z_all.block(q, t * D, 1, D);
    s.rw.row(b) = ds.rw_all.block(q, t * K, 1, K);
    s.a.row(b) = ds.actions.block(q, t * A, 1, A);
  }
  s.p0 = m.momentum_init(s.z0);
  return s;
}

// ---- what the deployed step does inside: the curl instruments, the squashings' factors ----

// Per B sub-step: F_max / (F_max + |force - control|), the factor psi scales the kick by; per A
// sub-step: V_alg / (V_alg + |lambda^-2 p|), the factor of the drift velocity before its
// Christoffel correction (the O(tau) correction is left out: this says how hard psi bites).
class SquashRecorder {
 public:
  std::vector<double> kick_factor, kick_ratio, drift_factor;  // kick_ratio: |force - control| / F_max
  CWM_CODEC_FIELDS(kick_factor, kick_ratio, drift_factor)
  void before(const SubStepEvent<double>& e) {
    const StepParams& par = e.c.params();
    if (e.letter() != 'A' || !(par.V_alg > 0)) return;
    for (Index b = 0; b < e.z().rows(); ++b) {
      const double v = inverse_metric_at(e.z().row(b).squaredNorm(), par.geometry()) * e.p().row(b).norm();
      drift_factor.push_back(par.V_alg / (par.V_alg + v));
    }
  }
  void after(const SubStepEvent<double>& e) {
    const StepParams& par = e.c.params();
    if (e.letter() == 'B' && par.F_max > 0) {
      const Mat<double> k = e.values().force - e.values().control;
      for (Index b = 0; b < k.rows(); ++b) {
        kick_factor.push_back(par.F_max / (par.F_max + k.row(b).norm()));
        kick_ratio.push_back(k.row(b).norm() / par.F_max);
      }
    }
  }
};

// Everything recorded along the deployed trajectories: every R sub-step through the training's
// curl instruments (the same |T|, turn and norm change learned_curl reports), the squashings'
// factors through SquashRecorder.
struct InsideRecord {
  std::vector<train::CurlSample> curl;  // plain numbers: the codec sends their bytes
  SquashRecorder squash;
  CWM_CODEC_FIELDS(curl, squash)
};

using train::quantile;

// ---- runs ----

// The named checkpoints: one step of h, one frame (N steps of h0), the rollout's horizon (H frames)
// and the long horizon (L horizons).
const std::vector<std::string> kCheckpoints = {"step", "frame", "horizon", "long"};
double checkpoint_time(const std::string& kind, double h, double h0, int N, int H, int L) {
  if (kind == "step") return h;
  if (kind == "frame") return N * h0;
  if (kind == "horizon") return H * N * h0;
  return L * H * N * h0;
}

// The steps a run at step h records: every step at h0 (the error's growth in t), else only the
// steps that end at a named checkpoint.
struct Checkpoint {
  long steps;
  double t;
};
bool same_time(double a, double b) { return std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b)); }

std::vector<Checkpoint> checkpoints(double h, double h0, int N, int H, int L, bool every_step) {
  const long n_long = std::lround(double(L * H * N) * h0 / h);
  std::vector<Checkpoint> out;
  for (long n = 1; n <= n_long; ++n) {
    const double t = double(n) * h;
    bool named = false;
    for (const std::string& k : kCheckpoints) named = named || same_time(t, checkpoint_time(k, h, h0, N, H, L));
    if (every_step || named) out.push_back({n, t});
  }
  return out;
}

struct Run {
  StepConfig sc;               // StepConfig and Checkpoint are plain numbers: the codec sends their bytes
  double h;
  std::vector<Checkpoint> at;
  std::vector<Mat<double>> z;  // one per checkpoint
  CWM_CODEC_FIELDS(sc, h, at, z)
};

Run run_config(const WorldModel<double>& m, const Starts& s, StepConfig sc, double h, const std::vector<Checkpoint>& at,
               const Scheme& consistent, InsideRecord* recorder) {
  WorldModelField<double> field(m);
  field.set_context(s.rw, s.a);
  Stepper<double> stepper(sc.keeps(kKick) ? seed_scheme() : consistent, params_for(m.config(), h, sc));
  ZeroNoise<double> noise;
  Run r{sc, h, at, {}};
  Mat<double> z = s.z0, p = s.p0;
  size_t next = 0;
  auto on_step = [&](const StepState<double>& st) {
    if (next < at.size() && st.step == at[next].steps) r.z.push_back(st.z), ++next;
  };
  if (recorder) {
    train::CurlObserver<double> curl(recorder->curl);
    integrate(stepper, z, p, field, noise, at.back().steps, on_step, Phi::Skip, ObserverList(curl, recorder->squash));
  } else
    integrate(stepper, z, p, field, noise, at.back().steps, on_step, Phi::Skip);
  return r;
}

// The hyperbolic distance without the reference's clamp (geom::distance clamps |(-x) (+) y| at
// 1e-5, so it never returns less than 2e-5: an error floor far above the references' accuracy):
// d = 2 asinh(|x - y| / sqrt((1 - |x|^2)(1 - |y|^2))), the closed form that stays accurate for
// nearby points.
Vec<double> exact_distance(const Mat<double>& x, const Mat<double>& y) {
  Vec<double> d(x.rows());
  for (Index b = 0; b < x.rows(); ++b)
    d(b) = 2 * std::asinh((x.row(b) - y.row(b)).norm() /
                          std::sqrt((1 - x.row(b).squaredNorm()) * (1 - y.row(b).squaredNorm())));
  return d;
}

// ---- reference ----

struct Reference {
  std::vector<double> times;
  std::vector<Mat<double>> z;
  double floor = 0;  // max hyperbolic distance between the (rtol, atol) and the halved solutions
  long rhs_evals = 0, steps = 0;
  const Mat<double>& at(double t) const {
    for (size_t i = 0; i < times.size(); ++i)
      if (same_time(times[i], t)) return z[i];
    throw std::logic_error("operating_point: no reference output at t = " + format_double(t));
  }
};

Reference solve_reference(const WorldModel<double>& m, const Starts& s, std::vector<double> times, double rtol,
                          double atol) {
  WorldModelField<double> field(m);
  field.set_context(s.rw, s.a);
  ref::ModelParams mp;
  mp.kind = ref::ModelKind::stated;
  mp.metric = ref::MetricKind::poincare;
  mp.gamma = m.config().gamma_friction;
  mp.beta_curl = m.config().use_boris ? m.config().beta_curl : 0.0;
  const ref::ContinuousModel model(field, mp);
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end(), same_time), times.end());
  const double t_end = times.back();
  const ref::Solution a = ref::solve(model, "cvode-adams", s.z0, s.p0, t_end, rtol, atol, times);
  const ref::Solution b = ref::solve(model, "cvode-adams", s.z0, s.p0, t_end, rtol / 2, atol / 2, times);
  Reference r{times, a.z_at, 0, a.rhs_evals + b.rhs_evals, a.steps};
  for (size_t i = 0; i < times.size(); ++i) r.floor = std::max(r.floor, exact_distance(a.z_at[i], b.z_at[i]).maxCoeff());
  return r;
}

// ---- per-model results ----

struct ErrorStats {
  double median = 0, max = 0;
};
ErrorStats error_stats(const Mat<double>& z, const Mat<double>& zr) {
  const Vec<double> d = exact_distance(z, zr);
  return {quantile(std::vector<double>(d.data(), d.data() + d.size()), 0.5), d.maxCoeff()};
}

std::string key_of(const std::string& model_name) {
  std::string k;
  for (char ch : model_name) k += std::isalnum(static_cast<unsigned char>(ch)) ? char(std::tolower(ch)) : '_';
  if (k.empty() || !std::islower(static_cast<unsigned char>(k[0]))) k = "m" + k;
  return k;
}

struct ModelResult {
  StudyModel model;
  ModelConfig config;
  bool data_matches = false;
  bool data_checked = false;
  Reference reference;
  std::vector<Run> runs;  // kConfigs x hs, config-major
  InsideRecord inside;
  double displacement_horizon = 0;  // median d(z0, z_ref(t_H))
  double deployed_displacement_horizon = 0;  // median d(z0, z_h(t_H)) of the deployed step
  Mat<double> z0;
  std::string data_fingerprint;
};

}  // namespace

int main(int argc, char** argv) {
  const RankSession ranks(argc, argv);
  Config cfg;
  const ConfigTable table = cfg.table();
  const StudyOptions opt = parse_cli(
      argc, argv, "operating_point",
      "The deployed step at each model's own operating point (own beta, min_length 0.03, h 0.01, squashing on, "
      "reference step) against SUNDIALS solutions of the continuous model at T_c = 0: one-step and horizon "
      "errors, each departure's contribution, the order in h, and whether a continuous limit exists",
      [&](CLI::App& app) { table.add_options(app); });
  return guarded("operating_point", [&] {
    if (opt.quick) {
      cfg.batch = 2;
      cfg.long_multiple = 1;
      cfg.hs = {0.0025, 0.005, 0.01, 0.02};
      cfg.fit_h_min = 0.005;
      cfg.rtol = 1e-8, cfg.atol = 1e-10;
    }
    const std::vector<StudyModel> models = select_models(cfg.models);
    const Scheme consistent = parse_scheme(cfg.consistent_kick);
    if (std::abs(letter_totals(consistent).of('B') - 1) > 1e-12 || !inconsistent_letters(letter_totals(consistent)).empty())
      throw InputError("operating_point: the consistent-kick scheme '" + cfg.consistent_kick + "' is not consistent");
    OutputDir out(opt.out_dir);
    const CsvHeader header = make_header(opt, table.json());

    std::vector<ModelResult> results;
    for (size_t mi = 0; mi < models.size(); ++mi) {
      ModelResult r{models[mi], {}, false, false, {}, {}, {}, 0, 0, {}, {}};
      const WorldModel<double> m = load_world_model(models[mi].weights.string());
      const ModelConfig& c = r.config = m.config();
      const double h0 = c.dt;
      if (std::find_if(cfg.hs.begin(), cfg.hs.end(), [&](double h) { return std::abs(h - h0) < 1e-12; }) == cfg.hs.end())
        throw InputError("operating_point: model '" + models[mi].name + "' has h = " + format_double(h0) +
                         ", which is not on the h grid");
      const Starts s = data_starts(m, cfg, derive_seed(opt.seed, mi));
      r.z0 = s.z0, r.data_fingerprint = s.fingerprint;
      const io::File wf = io::read(models[mi].weights.string());
      if (wf.metadata.count("training")) {
        const auto training = nlohmann::json::parse(wf.metadata.at("training"));
        if (training.contains("data_fingerprint")) {
          r.data_checked = true;
          r.data_matches = training.at("data_fingerprint").get<std::string>() == s.fingerprint;
        }
      }
      const int N = c.n_refine_steps, H = cfg.horizon, L = cfg.long_multiple;
      std::vector<std::vector<Checkpoint>> at(cfg.hs.size());
      std::vector<double> times;
      for (size_t hi = 0; hi < cfg.hs.size(); ++hi) {
        const double h = cfg.hs[hi];
        const double n_long = double(L * H * N) * h0 / h;
        if (std::abs(n_long - std::round(n_long)) > 1e-9)
          throw InputError("operating_point: h = " + format_double(h) + " does not divide the long horizon");
        at[hi] = checkpoints(h, h0, N, H, L, std::abs(h - h0) < 1e-12);
        for (const Checkpoint& k : at[hi]) times.push_back(k.t);
      }
      r.reference = solve_reference(m, s, times, cfg.rtol, cfg.atol);
      r.displacement_horizon = error_stats(s.z0, r.reference.at(H * N * h0)).median;

      std::vector<std::pair<StepConfig, size_t>> items;
      for (const StepConfig& sc : kConfigs)
        for (size_t hi = 0; hi < cfg.hs.size(); ++hi) items.push_back({sc, hi});
      r.runs.resize(items.size());
      // What one item records inside its steps: only the deployed step at the model's h does, the
      // others' stay empty (one slot per item, so that it travels with the item's run).
      std::vector<InsideRecord> inside(items.size());
      auto records = [&](size_t i) { return items[i].first.kept == kDeployed.kept && std::abs(cfg.hs[items[i].second] - h0) < 1e-12; };
      Progress bar("operating_point " + models[mi].name, items.size());
      distributed_for(
          items.size(), opt.threads,
          [&](size_t i) {
            const auto [sc, hi] = items[i];
            r.runs[i] = run_config(m, s, sc, cfg.hs[hi], at[hi], consistent, records(i) ? &inside[i] : nullptr);
            bar.advance();
          },
          [&](size_t i) { return std::tie(r.runs[i], inside[i]); });
      for (size_t i = 0; i < items.size(); ++i)
        if (records(i)) r.inside = std::move(inside[i]);
      for (const Run& x : r.runs)
        if (x.sc.kept == kDeployed.kept && same_time(x.h, h0))
          for (size_t i = 0; i < x.at.size(); ++i)
            if (same_time(x.at[i].t, H * N * h0)) r.deployed_displacement_horizon = error_stats(s.z0, x.z[i]).median;
      results.push_back(std::move(r));
    }

    // ---- CSVs ----
    auto find_run = [&](const ModelResult& r, StepConfig sc, double h) -> const Run& {
      for (const Run& x : r.runs)
        if (x.sc.kept == sc.kept && std::abs(x.h - h) < 1e-12) return x;
      throw std::logic_error("operating_point: missing run");
    };
    auto time_of = [&](const ModelResult& r, const std::string& kind, double h) {
      return checkpoint_time(kind, h, r.config.dt, r.config.n_refine_steps, cfg.horizon, cfg.long_multiple);
    };
    // Median and largest error over the batch of configuration sc at step h at a named checkpoint
    // (NaN where the checkpoint is not a multiple of h).
    auto error_at = [&](const ModelResult& r, StepConfig sc, double h, const std::string& kind) -> ErrorStats {
      const Run& x = find_run(r, sc, h);
      for (size_t i = 0; i < x.at.size(); ++i)
        if (same_time(x.at[i].t, time_of(r, kind, h))) return error_stats(x.z[i], r.reference.at(x.at[i].t));
      return {std::nan(""), std::nan("")};
    };
    // How far configuration a's state is from configuration b's at step h at a named checkpoint
    // (median over the batch): the perturbation the departures they differ in make on their own,
    // without the reference's help.
    auto shift_at = [&](const ModelResult& r, StepConfig a, StepConfig b, double h, const std::string& kind) -> ErrorStats {
      const Run &x = find_run(r, a, h), &y = find_run(r, b, h);
      for (size_t i = 0; i < x.at.size(); ++i)
        if (same_time(x.at[i].t, time_of(r, kind, h))) return error_stats(x.z[i], y.z[i]);
      return {std::nan(""), std::nan("")};
    };
    {
      // reference_displacement: how far the reference itself has moved, d(z0, z_ref(t)) (median).
      CsvWriter w(out.path("errors_t.csv"), header,
                  {"model", "config", "h", "steps", "t", "error_median", "error_max", "reference_displacement"});
      for (const ModelResult& r : results)
        for (const StepConfig& sc : kConfigs) {
          const Run& x = find_run(r, sc, r.config.dt);
          for (size_t i = 0; i < x.at.size(); ++i) {
            const Mat<double>& zr = r.reference.at(x.at[i].t);
            const ErrorStats e = error_stats(x.z[i], zr);
            w.row({r.model.name, sc.name(), x.h, x.at[i].steps, x.at[i].t, e.median, e.max, error_stats(r.z0, zr).median});
          }
        }
      w.close();
    }
    {
      CsvWriter w(out.path("errors_h.csv"), header, {"model", "config", "checkpoint", "h", "steps", "t", "error_median", "error_max"});
      for (const ModelResult& r : results)
        for (const StepConfig& sc : kConfigs)
          for (double h : cfg.hs) {
            for (const std::string& kind : kCheckpoints) {
              const ErrorStats e = error_at(r, sc, h, kind);
              if (!std::isfinite(e.median)) continue;
              const double t = time_of(r, kind, h);
              w.row({r.model.name, sc.name(), kind, h, std::lround(t / h), t, e.median, e.max});
            }
          }
      w.close();
    }
    // The order fits: slope of log error against log h (median over the batch) per checkpoint.
    // Over the h grid from the coarsest to the finest (halving_orders' order): the fit, and the
    // halving orders with the finest last.
    // The least-squares fit uses the window [fit_h_min, fit_h_max] only.
    auto order_of = [&](const ModelResult& r, StepConfig sc, const std::string& kind) {
      std::vector<double> x, y, all;
      for (auto h = cfg.hs.rbegin(); h != cfg.hs.rend(); ++h) {
        const double e = error_at(r, sc, *h, kind).median;
        all.push_back(e);
        if (*h >= cfg.fit_h_min * (1 - 1e-12) && *h <= cfg.fit_h_max * (1 + 1e-12)) x.push_back(*h), y.push_back(e);
      }
      return std::make_pair(log_log_fit(x, y, 3), halving_orders(all));
    };
    {
      CsvWriter w(out.path("orders.csv"), header,
                  {"model", "config", "checkpoint", "slope", "slope_se", "points", "halving_finest", "halving_next"});
      for (const ModelResult& r : results)
        for (const StepConfig& sc : kConfigs)
          for (const std::string kind : {"step", "horizon"}) {
            const auto [fit, halv] = order_of(r, sc, kind);
            w.row({r.model.name, sc.name(), kind, fit.slope, fit.slope_se, Index(fit.points), halv.back(),
                   halv[halv.size() - 2]});
          }
      w.close();
    }
    // The contributions: each departure off alone, and cumulatively, at h0. Three digits: the
    // medians over the batch are not more certain than that, the references far more.
    {
      CsvHeader th = header;
      th.extra.emplace_back("digits", "3");
      CsvWriter w(out.path("table_contributions.csv"), th,
                  {"model", "departure off", "one-step error (alone)", "horizon error (alone)", "horizon error (cumulative)"});
      for (const ModelResult& r : results) {
        const double h0 = r.config.dt;
        const std::vector<StepConfig> chain = cumulative_chain();
        w.row({r.model.name, "none (deployed)", error_at(r, kDeployed, h0, "step").median,
               error_at(r, kDeployed, h0, "horizon").median, error_at(r, kDeployed, h0, "horizon").median});
        for (int d = 0; d < kDepartures; ++d) {
          const StepConfig alone{kDeployed.kept & ~(1u << d)};
          w.row({r.model.name, std::string(kDepartureDocs[d]), error_at(r, alone, h0, "step").median,
                 error_at(r, alone, h0, "horizon").median, error_at(r, chain[size_t(d) + 1], h0, "horizon").median});
        }
      }
      w.close();
    }
    // The two squashings apart, at h0: kick squashing only, drift squashing only, both, none, the
    // rest of the step as deployed. "shift": the distance to the unsquashed step's state, i.e. what
    // the squashings of that row do to the step by themselves.
    {
      CsvHeader th = header;
      th.extra.emplace_back("digits", "3");
      CsvWriter w(out.path("table_squashing.csv"), th,
                  {"model", "squashing", "one-step error", "horizon error", "one-step shift from unsquashed",
                   "horizon shift from unsquashed"});
      for (const ModelResult& r : results) {
        const double h0 = r.config.dt;
        for (const SquashSetting& q : kSquashSettings)
          w.row({r.model.name, std::string(q.name), error_at(r, q.sc, h0, "step").median, error_at(r, q.sc, h0, "horizon").median,
                 shift_at(r, q.sc, kSquashOff, h0, "step").median, shift_at(r, q.sc, kSquashOff, h0, "horizon").median});
      }
      w.close();
    }

    // ---- summary ----
    Summary sum;
    sum.add("models", Index(results.size()), "models studied", 3);
    sum.add("batch", cfg.batch, "start states (training-data frames) per model", 3);
    sum.add("horizon", cfg.horizon, "frames of the rollout's horizon", 3);
    sum.add("long_multiple", cfg.long_multiple, "the long horizon in rollout horizons", 3);
    sum.add("h_min", cfg.hs.front(), "smallest h of the sweep", 3);
    sum.add("h_max", cfg.hs.back(), "largest h of the sweep", 3);
    sum.add("fit_h_min", cfg.fit_h_min, "smallest h of the least-squares window", 3);
    sum.add("fit_h_max", cfg.fit_h_max, "largest h of the least-squares window", 3);
    sum.add("rtol", cfg.rtol, "relative tolerance of the references", 2);
    sum.add("asymptotic_tol", cfg.asymptotic_tol, "halving orders within this of each other count as asymptotic", 2);
    sum.add("data_models_agree",
            Index(std::all_of(results.begin(), results.end(),
                              [&](const ModelResult& r) { return r.data_fingerprint == results.front().data_fingerprint; })),
            "1 if every model's configuration regenerates the same training data (same fingerprint)", 1);
    for (const ModelResult& r : results) {
      const std::string k = key_of(r.model.name) + "_";
      const ModelConfig& c = r.config;
      const double h0 = c.dt;
      sum.add(k + "beta", c.beta_curl, r.model.name + ": beta_curl", 3);
      sum.add(k + "h", h0, r.model.name + ": the model's h", 3);
      sum.add(k + "min_length", c.min_length, r.model.name + ": min_length l", 3);
      sum.add(k + "n_refine", c.n_refine_steps, r.model.name + ": steps per frame", 3);
      sum.add(k + "t_horizon", cfg.horizon * c.n_refine_steps * h0, r.model.name + ": time of the rollout's horizon", 3);
      sum.add(k + "t_long", cfg.long_multiple * cfg.horizon * c.n_refine_steps * h0, r.model.name + ": time of the long horizon", 3);
      sum.add(k + "d_model", c.d_model, r.model.name + ": d_model", 3);
      sum.add(k + "model_t_c", c.T_c, r.model.name + ": the temperature T_c its rollouts run at (0 here)", 3);
      if (r.data_checked)
        sum.add(k + "data_matches_training", Index(r.data_matches),
                r.model.name + ": 1 if the regenerated start data have the fingerprint of the model's training data", 1);
      sum.add(k + "reference_floor", r.reference.floor,
              r.model.name + ": max distance between the references at (rtol, atol) and at half of each", 2);
      sum.add(k + "reference_steps", r.reference.steps, r.model.name + ": CVODE steps of the reference solve", 2);
      sum.add(k + "displacement_horizon", r.displacement_horizon,
              r.model.name + ": median distance the reference moves over the rollout's horizon", 3);
      sum.add(k + "deployed_displacement_horizon", r.deployed_displacement_horizon,
              r.model.name + ": median distance the deployed step moves over the rollout's horizon", 3);
      // Inside the deployed step. A model without a curl has no R sub-steps (|T| = 0, no turn, no
      // norm change), one with min_length 0 no squashing (factor 1, ratio 0).
      auto q_or = [](const std::vector<double>& v, double q, double none) { return v.empty() ? none : quantile(v, q); };
      const bool rotated = !r.inside.curl.empty();
      const train::CurlInstruments ci = train::summarize_curl(r.inside.curl);
      auto curl_or = [&](double v, double none) { return rotated ? v : none; };
      sum.add(k + "t_q50", curl_or(ci.T_q50, 0), r.model.name + ": median |T| of the deployed R sub-steps", 3);
      sum.add(k + "t_q05", curl_or(ci.T_q05, 0), r.model.name + ": 5% quantile of |T|", 3);
      sum.add(k + "t_max", curl_or(ci.T_max, 0), r.model.name + ": largest |T|", 3);
      sum.add(k + "curl_angle_q50", curl_or(ci.angle_q50, 0),
              r.model.name + ": median angle the deployed R sub-steps turn p by (rad)", 3);
      sum.add(k + "curl_ratio_q50", curl_or(ci.ratio_q50, 1), r.model.name + ": median |p+|/|p-| of the deployed R sub-steps", 3);
      sum.add(k + "curl_friction_q50", curl_or(ci.friction_q50, 0),
              r.model.name + ": median decay rate of |p| the deployed R sub-steps cause (against gamma)", 3);
      sum.add(k + "curl_reflect_fraction", curl_or(ci.reflect_fraction, 0),
              r.model.name + ": fraction of R sub-steps that turn p by more than a right angle", 3);
      const SquashRecorder& sq = r.inside.squash;
      sum.add(k + "kick_factor_q50", q_or(sq.kick_factor, 0.5, 1), r.model.name + ": median factor psi_Fmax scales the kick by", 3);
      sum.add(k + "kick_over_fmax_q50", q_or(sq.kick_ratio, 0.5, 0),
              r.model.name + ": median raw kick |force - control| / F_max", 3);
      sum.add(k + "kick_factor_min", q_or(sq.kick_factor, 0.0, 1), r.model.name + ": smallest kick factor", 3);
      sum.add(k + "drift_factor_q50", q_or(sq.drift_factor, 0.5, 1),
              r.model.name + ": median factor psi_Valg scales the drift velocity by", 3);
      sum.add(k + "drift_factor_min", q_or(sq.drift_factor, 0.0, 1), r.model.name + ": smallest drift factor", 3);
      // Errors of the deployed step, and what remains with every departure off.
      for (const std::string& kind : kCheckpoints) {
        const ErrorStats e = error_at(r, kDeployed, h0, kind), s = error_at(r, kSplitting, h0, kind);
        sum.add(k + "error_" + kind, e.median, r.model.name + ": deployed step, median error at the " + kind, 2);
        sum.add(k + "error_" + kind + "_max", e.max, r.model.name + ": deployed step, largest error at the " + kind, 2);
        sum.add(k + "splitting_error_" + kind, s.median,
                r.model.name + ": every departure off (splitting alone), median error at the " + kind, 2);
      }
      sum.add(k + "error_step_h_min", error_at(r, kDeployed, cfg.hs.front(), "step").median,
              r.model.name + ": deployed step, median one-step error at the smallest h", 2);
      const StepConfig eps_off{kDeployed.kept & ~(1u << kEps)};
      sum.add(k + "error_step_h_min_without_eps", error_at(r, eps_off, cfg.hs.front(), "step").median,
              r.model.name + ": one-step error at the smallest h with the reference epsilons alone off", 2);
      sum.add(k + "error_horizon_h_min", error_at(r, kDeployed, cfg.hs.front(), "horizon").median,
              r.model.name + ": deployed step, median horizon error at the smallest h", 2);
      sum.add(k + "splitting_error_horizon_h_min", error_at(r, kSplitting, cfg.hs.front(), "horizon").median,
              r.model.name + ": every departure off, median horizon error at the smallest h", 2);
      sum.add(k + "relative_error_horizon", error_at(r, kDeployed, h0, "horizon").median / r.displacement_horizon,
              r.model.name + ": median horizon error over the median displacement", 2);
      for (int d = 0; d < kDepartures; ++d) {
        std::string dk = kDepartureNames[d];
        std::replace(dk.begin(), dk.end(), '-', '_');
        dk.erase(std::remove(dk.begin(), dk.end(), '.'), dk.end());
        const StepConfig alone{kDeployed.kept & ~(1u << d)};
        sum.add(k + "error_step_without_" + dk, error_at(r, alone, h0, "step").median,
                r.model.name + ": one-step error with " + kDepartureNames[d] + " alone off", 2);
        sum.add(k + "error_horizon_without_" + dk, error_at(r, alone, h0, "horizon").median,
                r.model.name + ": horizon error with " + kDepartureNames[d] + " alone off", 2);
        sum.add(k + "error_horizon_cumulative_" + dk, error_at(r, cumulative_chain()[size_t(d) + 1], h0, "horizon").median,
                r.model.name + ": horizon error with the departures up to " + kDepartureNames[d] + " off", 2);
      }
      // The squashings: both off together (the step at min_length 0), and each one's own
      // perturbation of the step, measured from the unsquashed step (table_squashing.csv).
      sum.add(k + "error_step_without_squash", error_at(r, kSquashOff, h0, "step").median,
              r.model.name + ": one-step error with both squashings off", 2);
      sum.add(k + "error_horizon_without_squash", error_at(r, kSquashOff, h0, "horizon").median,
              r.model.name + ": horizon error with both squashings off", 2);
      for (const SquashSetting& q : kSquashSettings) {
        if (q.sc.kept == kSquashOff.kept) continue;
        for (const std::string kind : {"step", "horizon"})
          sum.add(k + "squash_" + q.key + "_shift_" + kind, shift_at(r, q.sc, kSquashOff, h0, kind).median,
                  r.model.name + ": squashing " + q.name + ", median distance to the unsquashed step's state at the " + kind, 2);
      }
      // Orders and the asymptotic verdicts: a configuration is asymptotic when the orders of the
      // two finest halvings of h (horizon error) agree within asymptotic_tol and are clearly
      // positive, i.e. its error is falling like a power of h where h is smallest.
      std::map<std::string, bool> asymptotic;
      for (const auto& [sc, name] : {std::pair{kDeployed, "deployed"}, std::pair{kSquashOff, "squash_off"},
                                     std::pair{kSplitting, "splitting"}}) {
        for (const std::string kind : {"step", "horizon"}) {
          const auto [fit, halv] = order_of(r, sc, kind);
          sum.add(k + "order_" + kind + "_" + name, fit.slope,
                  r.model.name + ": " + name + ", least-squares slope of the " + kind + " error against h in the window", 2);
          sum.add(k + "order_" + kind + "_" + name + "_se", fit.slope_se, r.model.name + ": its standard error", 1);
          sum.add(k + "halving_" + kind + "_" + name + "_finest", halv.back(),
                  r.model.name + ": " + name + ", order of the finest halving of h (" + kind + " error)", 2);
          sum.add(k + "halving_" + kind + "_" + name + "_next", halv[halv.size() - 2],
                  r.model.name + ": " + name + ", order of the next-finest halving of h (" + kind + " error)", 2);
          if (kind == "horizon")
            asymptotic[name] = halv.size() > 2 && std::abs(halv.back() - halv[halv.size() - 2]) < cfg.asymptotic_tol &&
                               halv.back() > cfg.asymptotic_tol;
        }
        sum.add(k + "asymptotic_" + name, Index(asymptotic[name]),
                r.model.name + ": 1 if " + name + "'s horizon error falls like a power of h at the finest h", 1);
      }
      const bool meaningful = curl_or(ci.T_max, 0) < 1;
      sum.add(k + "rotation_meaningful", Index(meaningful), r.model.name + ": 1 if every |T| < 1 at the operating point", 1);
      sum.add(k + "continuous_limit", Index(asymptotic["splitting"] && meaningful),
              r.model.name + ": 1 if the step's splitting approximates the continuous model at h0 (|T| < 1 and asymptotic)", 1);
    }
    sum.write(out, header);

    // ---- figures ----
    const fs::path et = out.path("errors_t.csv"), eh = out.path("errors_h.csv");
    for (const ModelResult& r : results) {
      const std::string key = key_of(r.model.name);
      {
        Figure f;
        f.title = r.model.name + ": error against the continuous model at h = " + fields::format_param(r.config.dt) +
                  ", l = " + fields::format_param(r.config.min_length) + ", T_c = 0";
        f.x = {"time t", "model time", true, {}, {}};
        f.y = {"median d(z_h(t), z_ref(t))", "hyperbolic distance", true, {}, {}};
        for (const StepConfig& sc : kConfigs)
          f.series.push_back({et, "t", "error_median", {{"model", r.model.name}, {"config", sc.name()}}, "", sc.name(),
                              Style::lines});
        f.series.push_back({et, "t", "reference_displacement", {{"model", r.model.name}, {"config", kDeployed.name()}}, "",
                            "(scale) d(z0, z_ref(t)): the reference's own motion", Style::points});
        f.key = "bottom right";
        render(f, out.path("error_t_" + key));
      }
      {
        Figure f;
        f.title = r.model.name + ": error after one step and at the rollout's horizon against h (l = " +
                  fields::format_param(r.config.min_length) + " fixed)";
        f.x = {"step size h", "model time", true, {}, {}};
        f.y = {"median d(z_h, z_ref) after one step / at t_H", "hyperbolic distance", true, {}, {}};
        for (const StepConfig& sc : {kDeployed, kSquashOff, kSplitting})
          for (const std::string kind : {"horizon", "step"})
            f.series.push_back({eh, "h", "error_median", {{"model", r.model.name}, {"config", sc.name()}, {"checkpoint", kind}},
                                "", sc.name() + " (" + kind + ")", Style::linespoints});
        const double e0 = error_at(r, kSplitting, cfg.hs.front(), "horizon").median;
        f.slopes.push_back({1, cfg.hs.front(), e0, "slope 1"});
        f.slopes.push_back({2, cfg.hs.front(), e0, "slope 2"});
        f.key = "bottom right";
        render(f, out.path("error_h_" + key));
      }
    }
    for (const auto& name : out.commit()) std::cout << (opt.out_dir / name).string() << '\n';
  });
}
