// convergence: the strong order of every scheme, and the continuous system it converges to.
//
// At zero temperature (T_c = 0) every scheme is a deterministic one-step map, and its result at a
// fixed time t_end is compared with SUNDIALS CVODE (Adams, tight tolerances) solutions of the
// continuous models of integrators/reference/continuous_model.hpp for h = 2^-k. The error is the
// largest Euclidean distance |z_h - z_ref| over a batch of initial conditions; the observed order
// is log2 of the error ratio of each halving, and the least-squares slope of log error against
// log h over the range where the error is above the reference's own accuracy.
//
// Which system. A splitting is consistent with the ODE whose vector field is the sum of its
// sub-steps' fields weighted by the letters' totals per step. The presets other than `seed` have
// totals B 1, R 1, A 1, O 1. The seed step B/2 R B/2 A/2 O A/2 B/2 has B 1.5: per step it applies
// 1.5 h of kick, so it is consistent with
//     dz/dt = g p,   dp/dt = -1.5 (force - control) - gamma p + beta g F p   (+ geodesic term),
// i.e. the same continuous model with force and control scaled by 3/2 (the curl is not scaled:
// R totals 1). Which of the stated and Hamiltonian models a drift belongs to follows from what
// it does with p: the geodesic drift is the exact flow of 1/2 g |p|^2 and carries the geodesic
// term -1/2 |p|^2 grad g; the seed, exp and euclidean drifts leave p unchanged and move z by
// tau g p to first order, so they are consistent with the stated model only (and only at first
// order: their second-order terms match neither dz/dt = g p at fixed p nor the geodesic). VV has
// no O step, so it ignores the friction. Every configuration is therefore compared with eight
// references, {stated, hamiltonian} x {force x 1, force x 1.5} x {friction gamma, none}, and the
// system it converges to is the one it is closest to at the finest h.
//
// Sweep: every preset x every drift variant x (on fields with a curl) every rotation variant,
// and for `seed` each of these with the reference and the exact metric factors, on every field
// including the world models (fixed chart weights and action; one field per model of
// results/model/models.json or --models: `world_model` for the default, `world_model_<name>` for
// the others, the same start states for all). Squashing bounds are off (min_length = 0): they are
// O(h) perturbations by construction and belong to the cfl study.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <tuple>

#include <Eigen/SVD>

#include "common/config_table.hpp"
#include "common/csv.hpp"
#include "common/figure.hpp"
#include "common/fit.hpp"
#include "common/model_outputs.hpp"
#include "common/output_dir.hpp"
#include "common/distributed_for.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "common/provenance.hpp"
#include "common/start_states.hpp"
#include "common/strong_error.hpp"
#include "common/study_cli.hpp"
#include "common/summary.hpp"
#include "common/uncertainty.hpp"
#include "common/work_precision.hpp"
#include "integrators/fields/field_spec.hpp"
#include "integrators/fits/model_targets.hpp"
#include "random/noise.hpp"
#include "integrators/reference/continuous_model.hpp"
#include "integrators/reference/solvers.hpp"
#include "integrators/schemes/presets.hpp"
#include "integrators/schemes/integrate.hpp"
#include "integrators/substeps/variant_names.hpp"
#include "model/model_io.hpp"

namespace {

using namespace cwm;
using namespace cwm::study;
namespace fs = std::filesystem;
namespace ref = cwm::reference;

// ---- configuration ----

struct FieldCase {
  std::string key;    // short name used in CSVs and tables
  std::string spec;   // field spec (analytic) or "world-model"
  bool world_model = false;
  std::string model = "";  // world model: its name in results/model/models.json (set per run)
};
void to_json(nlohmann::json& j, const FieldCase& c) {
  j = {{"key", c.key}, {"spec", c.spec}};
  if (!c.model.empty()) j["model"] = c.model;
}

struct Config {
  std::vector<FieldCase> fields = {
      {"harmonic", "harmonic:omega=2", false},
      {"drive", "hyperbolic-drive:alpha=0.5", false},
      {"double_well", "double-well:a=4,b=0.5", false},
      {"curl_one", "harmonic:omega=1+rank2-curl:s=2", false},
      {"curl_multi", "harmonic:omega=1+multiplane-curl:s=2,planes=2", false},
      {"world_model", "world-model", true},
  };
  int dim = 4;                       // analytic fields
  int batch = 8, wm_batch = 4;       // initial conditions
  double t_end = 1.0, wm_t_end = 0.5;
  int k_min = 2, k_max = 11, wm_k_max = 10;  // h = 2^-k
  double gamma = 1.0;                // friction (T_c = 0: the O step is the exact decay e^{-gamma tau})
  double beta_curl = 1.0;            // analytic fields
  // Each world model runs at its own beta_curl when the sweep resolves its own curl: when that
  // curl turns p by at most wm_resolved_turn radians per step at the finest world-model h
  // (rate |beta lambda^-2 F|_2 at the start states times 2^-wm_k_max). Otherwise, as for the
  // default model, whose trained curl is so strong (|beta lambda^-2 F| ~ 1e4 inside the ball) that
  // no h >= 2^-16 is in the asymptotic regime, it runs at wm_beta_scale times its own beta_curl.
  // The summary (wm_beta_curl, wm_beta_multiplier), the CSV header (wm_beta_curl line) and the
  // figure titles say which beta each model ran at.
  double wm_beta_scale = 1e-3;
  double wm_resolved_turn = 0.01;
  double r_min = 0.2, r_max = 0.5;   // start radii, uniform
  double speed = 0.4;                // Euclidean start speed |dz/dt| = |g p|
  double rtol = 1e-12, atol = 1e-13; // reference tolerances (cvode-adams; arkode-erk checks it)
  double fit_h_max = 0.0625;         // slopes fitted over h <= fit_h_max ...
  double fit_floor_factor = 30;      // ... and errors above this multiple of the reference floor
  double settle_tolerance = kSettleTolerance;  // the settled window's halving orders agree to this (fit.hpp)
  std::string models;                // default: every model of results/model/models.json
  int wm_chart = -1;                 // fixed chart weights: uniform (-1) or one-hot
  double wm_action = 0.5;            // fixed action, every component

  ConfigTable table() {
    return ConfigTable()
        .value("fields", fields)
        .value("dim", dim)
        .value("batch", batch)
        .value("wm_batch", wm_batch)
        .value("t_end", t_end)
        .value("wm_t_end", wm_t_end)
        .value("k_min", k_min)
        .option("k_max", k_max, "finest step 2^-k on the analytic fields", CLI::Range(3, 16))
        .option("wm_k_max", wm_k_max, "finest step 2^-k on the world model", CLI::Range(3, 16))
        .option("gamma", gamma, "friction", CLI::NonNegativeNumber)
        .value("beta_curl", beta_curl)
        .option("wm_beta_scale", wm_beta_scale, "beta_curl multiplier of a world model whose own curl the sweep does not resolve",
                CLI::NonNegativeNumber)
        .option("wm_resolved_turn", wm_resolved_turn,
                "a world model runs at its own beta_curl if its curl turns p by at most this (rad) per finest step",
                CLI::NonNegativeNumber)
        .value("r_min", r_min)
        .value("r_max", r_max)
        .value("speed", speed)
        .value("rtol", rtol)
        .value("atol", atol)
        .constant("reference_solver", "cvode-adams")
        .constant("check_solver", "arkode-erk")
        .value("fit_h_max", fit_h_max)
        .value("fit_floor_factor", fit_floor_factor)
        .value("settle_tolerance", settle_tolerance)
        .models("models", models)
        .option("wm_chart", wm_chart, "world model's fixed chart: -1 uniform weights, else one-hot")
        .option("wm_action", wm_action, "world model's fixed action (every component)")
        .constant("min_length", 0.0);
  }
};

// ---- the eight reference systems ----

// The continuous model (stated or Hamiltonian), with force and control scaled by 1 or 1.5, and
// with the study's friction or none (VV has no O step: it integrates the frictionless system).
using System = ContinuousSystem;
std::vector<System> make_systems() {
  std::vector<System> s;
  for (bool fl : {false, true})
    for (double scale : {1.0, 1.5})
      for (ref::ModelKind k : {ref::ModelKind::hamiltonian, ref::ModelKind::stated})
        s.push_back({ref::to_string(k) + (scale != 1.0 ? "-force1.5" : "") + (fl ? "-frictionless" : ""), k, scale, fl});
  return s;
}
const std::vector<System> kSystems = make_systems();

// ---- scheme configurations ----

struct Variant {
  std::string preset;
  SchemeVariants v;
  bool is_default = true;  // the preset's own defaults

  std::string label() const {
    if (is_default) return preset;
    const SchemeVariants d = find_preset(preset)->variants;
    std::string s = preset + "[";
    std::string sep;
    if (v.drift != d.drift) s += sep + "drift=" + to_string(v.drift), sep = ";";
    if (v.rotation != d.rotation) s += sep + "rot=" + to_string(v.rotation), sep = ";";
    if (v.factors != d.factors) s += sep + "factors=" + to_string(v.factors), sep = ";";
    return s + "]";
  }
  auto key() const { return std::make_tuple(preset, int(v.drift), int(v.rotation), int(v.factors)); }
};

const std::vector<DriftVariant> kDrifts = {DriftVariant::Seed, DriftVariant::Exp, DriftVariant::Geodesic,
                                           DriftVariant::Euclidean};
// The rotations of the committed sweep. boris-tan, whose point is a single plane's angle, is the
// rotation study's (its orders on the analytic fields are those of classic Boris at small |T|).
const std::vector<RotationVariant> kRotations = {RotationVariant::BorisReference, RotationVariant::Boris,
                                                 RotationVariant::Cayley, RotationVariant::Exp,
                                                 RotationVariant::Naive};

// Every preset in `presets` x every drift x (on fields with a curl) every rotation, and for
// `seed` each of these with both metric factors: the whole product, defaults first.
std::vector<Variant> sweep(const std::vector<std::string>& presets, bool curl) {
  std::vector<Variant> out;
  std::set<std::tuple<std::string, int, int, int>> seen;
  auto add = [&](Variant x) {
    const SchemeVariants d = find_preset(x.preset)->variants;
    x.is_default = x.v.drift == d.drift && x.v.rotation == d.rotation && x.v.factors == d.factors && x.v.kick == d.kick;
    if (seen.insert(x.key()).second) out.push_back(x);
  };
  for (const std::string& name : presets) {
    const SchemePreset* p = find_preset(name);
    add({name, p->variants});
    std::vector<MetricFactors> factors = {p->variants.factors};
    if (name == "seed") factors.push_back(MetricFactors::Exact);
    const std::vector<RotationVariant> rotations = curl ? kRotations : std::vector<RotationVariant>{p->variants.rotation};
    for (MetricFactors mf : factors)
      for (DriftVariant d : kDrifts)
        for (RotationVariant r : rotations) {
          Variant x{name, p->variants};
          x.v.drift = d, x.v.rotation = r, x.v.factors = mf;
          add(x);
        }
  }
  return out;
}

std::vector<std::string> preset_names() {
  std::vector<std::string> n;
  for (const SchemePreset& p : scheme_presets()) n.push_back(p.name);
  return n;
}

// ---- initial conditions and references ----

// References and runs: common/strong_error.hpp (shared with `cwm compare`).
using Reference = StrongReference;

Reference solve_reference(const Field<double>& base, const System& sys, double gamma, double beta, const Start& s,
                          double t_end, double rtol, double atol) {
  return solve_strong_reference(base, sys, gamma, beta, s, t_end, rtol, atol);
}

// ---- scheme runs ----

using RunResult = HalvingRuns;

}  // namespace

namespace cwm::study {
// What travels between MPI ranks (distributed_for): the references and the runs, whole.
CWM_CODEC_FIELDS_OF(StrongReference, r, r.z, r.p, r.floor, r.r_min, r.r_max, r.rhs_evals)
CWM_CODEC_FIELDS_OF(HalvingRuns, r, r.z, r.p, r.steps, r.force_evals, r.curl_evals, r.cpu_seconds)
}  // namespace cwm::study

namespace {

RunResult run_scheme(const Variant& var, const Field<double>& field, double gamma, double beta, const Start& s,
                     double t_end, int k_min, int k_max) {
  return run_halvings(find_preset(var.preset)->scheme(), var.v, field, gamma, beta, s, t_end, k_min, k_max);
}

double velocity_error(const Mat<double>& z, const Mat<double>& p, const Mat<double>& zr, const Mat<double>& pr) {
  double e = 0;
  for (Index b = 0; b < z.rows(); ++b) {
    const double g = std::pow(0.5 * (1 - z.row(b).squaredNorm()), 2);
    const double gr = std::pow(0.5 * (1 - zr.row(b).squaredNorm()), 2);
    e = std::max(e, (g * p.row(b) - gr * pr.row(b)).norm());
  }
  return e;
}

struct OrderRow {
  std::string field, config, system;
  Variant var;
  double order_lsq = 0, order_finest = 0, error_finest = 0, error_coarsest = 0;
  int fit_points = 0;
  SettledOrder settled = {};  // the order over the asymptotic (settled) window, what the tables report
};

// ---- figures ----

// Where the world-model runs depart from the model's own settings (its beta_curl, T_c and
// min_length, its encoder's chart weights, its jumps and a free action), for the figure titles.
// Kept short: a 900-pixel title holds about 115 characters.
std::string wm_conditions(const Config& cfg, const std::string& model, double beta_multiplier) {
  const std::string beta = beta_multiplier == 1 ? std::string("own beta_curl") : "beta_curl x " + cwm::fields::format_param(beta_multiplier);
  return (model == "default" ? std::string("world-model") : model) + ", " + beta + ", T_c = 0, no bounds/jumps, " +
         (cfg.wm_chart < 0 ? std::string("uniform charts") : "chart " + std::to_string(cfg.wm_chart)) +
         ", action " + cwm::fields::format_param(cfg.wm_action);
}

// The stiffness of a field's curl at coupling beta: the largest gyration rate |beta lambda^-2 F|_2
// (the spectral norm of the antisymmetric generator) over the start states z0.
double curl_rate(const Field<double>& field, const Mat<double>& z0, double beta) {
  Mat<double> F;
  field.curl(z0, F);
  const int D = int(z0.cols());
  double rate = 0;
  for (Index b = 0; b < z0.rows(); ++b) {
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> Fb(F.row(b).data(), D, D);
    const double s2 = Eigen::JacobiSVD<Eigen::MatrixXd>(Fb).singularValues()(0);
    const double l = 2 / (1 - z0.row(b).squaredNorm());  // conformal factor lambda(z)
    rate = std::max(rate, beta * s2 / (l * l));
  }
  return rate;
}

Figure error_figure(const std::string& title, const fs::path& csv) {
  Figure f;
  f.title = title;
  f.x = {"step size h", "time units", true, {}, {}};
  f.y = {"error max_b |z_h(t_end) - z_ref(t_end)|", "dimensionless", true, {}, {}};
  f.key = "bottom right";
  (void)csv;
  return f;
}

void add_slopes(Figure& f, double h0, double e0) {
  f.slopes.push_back({1, h0, e0, "slope 1"});
  f.slopes.push_back({2, h0, e0 / 8, "slope 2"});
}

}  // namespace

int main(int argc, char** argv) {
  const RankSession ranks(argc, argv);
  Config cfg;
  const ConfigTable table = cfg.table();
  const StudyOptions opt = parse_cli(
      argc, argv, "convergence",
      "Strong error at a fixed time against SUNDIALS reference solutions (T_c = 0) for h = 2^-k: every "
      "preset, drift, rotation, continuous model (stated, hamiltonian) and field (analytic and the world "
      "model); observed orders and the system each scheme converges to",
      [&](CLI::App& app) { table.add_options(app); });
  return guarded("convergence", [&] {
    if (opt.quick) {
      cfg.k_max = 6;
      cfg.wm_k_max = 5;
      cfg.batch = 4;
      cfg.wm_batch = 2;
      cfg.rtol = 1e-10, cfg.atol = 1e-11;
      cfg.fit_h_max = 0.25;
    }
    // Fields. The configured world-model case stands for one field per model; each model is loaded
    // once and shared (evaluation is const).
    const std::vector<StudyModel> models = select_models(cfg.models);
    std::vector<WorldModel<double>> wms;
    for (const StudyModel& m : models) wms.push_back(load_world_model(m.weights.string()));
    {
      std::vector<FieldCase> expanded;
      for (const FieldCase& fc : cfg.fields) {
        if (!fc.world_model) {
          expanded.push_back(fc);
          continue;
        }
        for (const StudyModel& m : models) expanded.push_back({model_name_of(m, fc.key), fc.spec, true, m.name});
      }
      cfg.fields = expanded;
    }
    auto field_case = [&](const std::string& key) -> const FieldCase& {
      for (const FieldCase& fc : cfg.fields)
        if (fc.key == key) return fc;
      throw std::logic_error("convergence: no field " + key);
    };
    auto is_world_model = [&](const std::string& key) { return field_case(key).world_model; };
    auto wm_of = [&](const FieldCase& fc) -> const WorldModel<double>& {
      for (size_t k = 0; k < models.size(); ++k)
        if (models[k].name == fc.model) return wms[k];
      throw std::logic_error("convergence: field " + fc.key + " names no loaded model");
    };
    std::vector<std::unique_ptr<Field<double>>> fields;
    std::vector<double> betas;
    for (const FieldCase& fc : cfg.fields) {
      if (fc.world_model) {
        const WorldModel<double>& model = wm_of(fc);
        const ModelConfig& mc = model.config();
        const Mat<double> rw = fits::chart_weights_row(mc.num_charts, cfg.wm_chart);
        const Mat<double> a = Mat<double>::Constant(1, mc.action_width(), cfg.wm_action);
        fields.push_back(std::make_unique<fits::FixedContextModelField<double>>(model, rw, a));
        betas.push_back(mc.use_boris ? mc.beta_curl : 0.0);  // its own; scaled below if the sweep cannot resolve it
      } else {
        fields.push_back(fields::make_field<double>(fc.spec, cfg.dim));
        betas.push_back(cfg.beta_curl);
      }
    }
    const size_t nf = cfg.fields.size();
    // Start states seeded by the field's index; every world model uses the first one's, so the
    // models are compared from the same states.
    std::vector<Start> starts;
    size_t first_wm = nf;
    for (size_t f = 0; f < nf; ++f) {
      const bool wm = cfg.fields[f].world_model;
      if (wm && first_wm == nf) first_wm = f;
      starts.push_back(make_start(wm ? cfg.wm_batch : cfg.batch, fields[f]->dim(), cfg.r_min, cfg.r_max, cfg.speed,
                                  derive_seed(opt.seed, wm ? first_wm : f)));
    }
    auto t_end_of = [&](size_t f) { return cfg.fields[f].world_model ? cfg.wm_t_end : cfg.t_end; };
    auto k_max_of = [&](size_t f) { return cfg.fields[f].world_model ? cfg.wm_k_max : cfg.k_max; };
    // Each world model's beta: its own where its own curl is resolved at the finest h, else
    // wm_beta_scale times its own (Config::wm_resolved_turn).
    std::vector<double> own_rates(nf, 0.0), beta_multipliers(nf, 1.0);
    for (size_t f = 0; f < nf; ++f) {
      if (!cfg.fields[f].world_model || betas[f] == 0) continue;
      own_rates[f] = curl_rate(*fields[f], starts[f].z0, betas[f]);
      if (own_rates[f] * std::ldexp(1.0, -cfg.wm_k_max) > cfg.wm_resolved_turn) beta_multipliers[f] = cfg.wm_beta_scale;
      betas[f] *= beta_multipliers[f];
    }

    // Work items: (field, variant).
    struct Item {
      size_t field;
      Variant var;
    };
    std::vector<Item> items;
    const std::vector<std::string> all = preset_names();
    for (size_t f = 0; f < nf; ++f)
      for (const Variant& v : sweep(all, fields[f]->has_curl())) items.push_back({f, v});
    const size_t n_refs = nf * kSystems.size();
    Progress progress("convergence", n_refs + items.size());

    std::vector<Reference> refs(n_refs);
    distributed_for(n_refs, opt.threads, [&](size_t i) {
      const size_t f = i / kSystems.size(), s = i % kSystems.size();
      refs[i] = solve_reference(*fields[f], kSystems[s], cfg.gamma, betas[f], starts[f], t_end_of(f), cfg.rtol, cfg.atol);
      progress.advance();
    }, [&](size_t i) { return std::tie(refs[i]); });
    std::vector<RunResult> runs(items.size());
    distributed_for(items.size(), opt.threads, [&](size_t i) {
      const Item& it = items[i];
      runs[i] = run_scheme(it.var, *fields[it.field], cfg.gamma, betas[it.field], starts[it.field],
                           t_end_of(it.field), cfg.k_min, k_max_of(it.field));
      progress.advance();
    }, [&](size_t i) { return std::tie(runs[i]); });

    OutputDir out(opt.out_dir);
    nlohmann::json config = table.json();
    config["models"] = models_config(models);
    CsvHeader header = make_header(opt, config);
    {
      std::string line;  // "default 1e-04 (0.001 x own), torch-d32 0.1 (own), ..."
      for (size_t f = 0; f < nf; ++f)
        if (cfg.fields[f].world_model)
          line += (line.empty() ? "" : ", ") + cfg.fields[f].model + " " + cwm::fields::format_param(betas[f]) +
                  (beta_multipliers[f] == 1 ? std::string(" (own)") : " (" + cwm::fields::format_param(beta_multipliers[f]) + " x own)");
      if (!line.empty()) header.extra.emplace_back("wm_beta_curl", line);
    }

    // References: accuracy floor and the radius range the trajectories stay in.
    CsvWriter rcsv(out.path("references.csv"), header,
                   {"field", "spec", "system", "t_end", "batch", "floor", "r_min", "r_max", "rhs_evals"});
    for (size_t f = 0; f < nf; ++f)
      for (size_t s = 0; s < kSystems.size(); ++s) {
        const Reference& r = refs[f * kSystems.size() + s];
        rcsv.row({cfg.fields[f].key, fields[f]->name(), kSystems[s].name, t_end_of(f), Index(starts[f].z0.rows()),
                  r.floor, r.r_min, r.r_max, r.rhs_evals});
      }
    rcsv.close();

    // Errors: one row per (field, configuration, system, h).
    CsvWriter ecsv(out.path("errors.csv"), header,
                   {"field", "config", "preset", "drift", "rotation", "factors", "default", "system", "k", "h",
                    "steps", "error", "velocity_error", "order_halving"});
    std::vector<OrderRow> orders;
    for (size_t i = 0; i < items.size(); ++i) {
      const Item& it = items[i];
      const size_t f = it.field;
      for (size_t s = 0; s < kSystems.size(); ++s) {
        const Reference& r = refs[f * kSystems.size() + s];
        OrderRow o{cfg.fields[f].key, it.var.label(), kSystems[s].name, it.var};
        std::vector<std::pair<double, double>> pts;
        double prev = std::nan("");
        std::vector<double> hs, es;
        const double floor = std::max(r.floor, 1e-15) * cfg.fit_floor_factor;
        for (size_t j = 0; j < runs[i].z.size(); ++j) {
          const int k = cfg.k_min + int(j);
          const double h = std::ldexp(1.0, -k);
          const double e = (runs[i].z[j] - r.z).rowwise().norm().maxCoeff();
          const double ev = velocity_error(runs[i].z[j], runs[i].p[j], r.z, r.p);
          const double local = std::isnan(prev) ? std::nan("") : std::log2(prev / e);
          ecsv.row({o.field, o.config, it.var.preset, to_string(it.var.v.drift), to_string(it.var.v.rotation),
                    to_string(it.var.v.factors), it.var.is_default, o.system, k, h, std::lround(t_end_of(f) / h), e, ev,
                    local});
          if (h <= cfg.fit_h_max * (1 + 1e-12) && e > floor) pts.emplace_back(std::log2(h), std::log2(e));
          hs.push_back(h), es.push_back(e);
          if (j == 0) o.error_coarsest = e;
          o.error_finest = e;
          o.order_finest = local;
          prev = e;
        }
        o.order_lsq = fit_line(pts).slope;
        o.fit_points = int(pts.size());
        o.settled = settled_order(hs, es, cfg.fit_h_max, floor, cfg.settle_tolerance);
        orders.push_back(o);
      }
    }
    ecsv.close();

    // Orders: one row per (field, configuration, system), and which system each converges to.
    // The limit is the nearest system at the finest h, provided the error still decreases there
    // (finest halving order > 1/2); otherwise the configuration converges to nothing.
    std::map<std::pair<std::string, std::string>, std::string> converges_to;  // (field, config) -> system
    std::map<std::pair<std::string, std::string>, std::string> nearest;
    for (size_t i = 0; i < orders.size(); i += kSystems.size()) {
      size_t best = i;
      for (size_t s = i; s < i + kSystems.size(); ++s)
        if (orders[s].error_finest < orders[best].error_finest) best = s;
      nearest[{orders[i].field, orders[i].config}] = orders[best].system;
      converges_to[{orders[i].field, orders[i].config}] = orders[best].order_finest > 0.5 ? orders[best].system : "none";
    }
    CsvWriter ocsv(out.path("orders.csv"), header,
                   {"field", "config", "preset", "drift", "rotation", "factors", "default", "system", "order_lsq",
                    "order_finest", "fit_points", "order", "order_se", "order_status", "window_h_min",
                    "window_h_max", "window_points", "error_coarsest", "error_finest", "converges_to", "nearest",
                    "is_nearest"});
    for (const OrderRow& o : orders) {
      const std::string lim = converges_to.at({o.field, o.config}), near = nearest.at({o.field, o.config});
      ocsv.row({o.field, o.config, o.var.preset, to_string(o.var.v.drift), to_string(o.var.v.rotation),
                to_string(o.var.v.factors), o.var.is_default, o.system, o.order_lsq, o.order_finest, o.fit_points,
                o.settled.order, o.settled.order_se, to_string(o.settled.status), o.settled.h_min, o.settled.h_max,
                Index(o.settled.points), o.error_coarsest, o.error_finest, lim, near, near == o.system});
    }
    ocsv.close();

    // Order classes over the analytic fields: every configuration's least-squares order against
    // the system it converges to on each field, classified 2 (all within 0.15 of 2), 1 (all within
    // 0.15 of 1), none (no field converges) or other, against the rule derived from the splitting
    // theory: second order iff the scheme is symmetric with every letter summing to h (a Strang
    // composition of exact or second-order sub-flows), the drift is the exact geodesic flow, the
    // rotation is at least second order (not naive) and the metric factors are exact; no limit iff
    // the reference's Mobius epsilon acts (reference factors with a drift through the Mobius
    // addition); else first.
    auto predicted_class = [](const Variant& v) {
      const Scheme sc = find_preset(v.preset)->scheme();
      bool symmetric = true;
      for (size_t i = 0, n = sc.steps.size(); i < n; ++i)
        symmetric = symmetric && sc.steps[i].op == sc.steps[n - 1 - i].op && sc.steps[i].fraction == sc.steps[n - 1 - i].fraction;
      const bool consistent = inconsistent_letters(letter_totals(sc)).empty();
      // The seed and exp drifts add through the reference's Mobius addition; euclidean adds plainly.
      const bool eps = v.v.factors == MetricFactors::Reference &&
                       (v.v.drift == DriftVariant::Seed || v.v.drift == DriftVariant::Exp);
      if (eps) return std::string("none");
      const bool exact_factors = v.v.factors == MetricFactors::Exact || v.v.drift == DriftVariant::Geodesic;
      return symmetric && consistent && exact_factors && v.v.drift == DriftVariant::Geodesic && v.v.rotation != RotationVariant::Naive
                 ? std::string("2")
                 : std::string("1");
    };
    int n_class2 = 0, n_class1 = 0, n_none = 0, n_other = 0, n_exceptions = 0;
    {
      CsvWriter ccsv(out.path("order_classes.csv"), header,
                     {"config", "preset", "drift", "rotation", "factors", "fields", "order_min", "order_max", "class",
                      "predicted"});
      std::vector<std::string> seen_configs;
      std::map<std::string, Variant> var_of;
      for (const Item& it : items)
        if (!cfg.fields[it.field].world_model && !var_of.count(it.var.label()))
          seen_configs.push_back(it.var.label()), var_of.emplace(it.var.label(), it.var);
      for (const std::string& c : seen_configs) {
        double lo = 1e300, hi = -1e300;
        int nfields = 0, converging = 0;
        for (const OrderRow& o : orders) {
          if (o.config != c || is_world_model(o.field)) continue;
          const std::string lim = converges_to.at({o.field, o.config});
          const std::string shown = lim == "none" ? nearest.at({o.field, o.config}) : lim;
          if (o.system != shown) continue;
          ++nfields, converging += lim != "none";
          lo = std::min(lo, o.order_lsq), hi = std::max(hi, o.order_lsq);
        }
        std::string cls = "other";
        if (converging == 0) cls = "none";
        else if (converging == nfields && lo > 1.85 && hi < 2.15) cls = "2";
        else if (converging == nfields && lo > 0.85 && hi < 1.15) cls = "1";
        const Variant& v = var_of.at(c);
        const std::string pred = predicted_class(v);
        (cls == "2" ? n_class2 : cls == "1" ? n_class1 : cls == "none" ? n_none : n_other) += 1;
        n_exceptions += cls != pred;
        ccsv.row({c, v.preset, to_string(v.v.drift), to_string(v.v.rotation), to_string(v.v.factors), nfields, lo, hi,
                  cls, pred});
      }
      ccsv.close();
    }

    // The paper's table: selected configurations, order against the system each converges to, per field.
    auto order_of = [&](const std::string& field, const std::string& config, const std::string& system) {
      for (const OrderRow& o : orders)
        if (o.field == field && o.config == config && o.system == system) return o.order_lsq;
      return std::nan("");
    };
    // The order over the settled window (fit.hpp): what the tables and the summary report.
    auto settled_of = [&](const std::string& field, const std::string& config, const std::string& system) {
      for (const OrderRow& o : orders)
        if (o.field == field && o.config == config && o.system == system) return o.settled;
      return SettledOrder{};
    };
    // A table cell: the order with its standard error in units of the last digit, "2.0001(3)", or
    // why there is none (unsettled, not-converging, too-few-points).
    auto order_cell = [&](const std::string& field, const std::string& config, const std::string& system) -> Cell {
      const SettledOrder o = settled_of(field, config, system);
      return o.reported() ? format_concise(o.order, o.order_se) : std::string(to_string(o.status));
    };
    auto limit_of = [&](const std::string& config) {
      // The system the configuration converges to on the analytic fields (unanimous, else "mixed").
      std::string lim;
      for (const FieldCase& fc : cfg.fields) {
        const auto it = converges_to.find({fc.key, config});
        if (it == converges_to.end() || fc.world_model) continue;
        if (lim.empty()) lim = it->second;
        else if (lim != it->second) return std::string("mixed");
      }
      return lim;
    };
    // The system whose error the table reports: the limit, or the nearest system when there is none.
    auto shown_system = [&](const std::string& field, const std::string& config, const std::string& lim) {
      if (lim != "none" && lim != "mixed") return lim;
      const auto it = nearest.find({field, config});
      return it == nearest.end() ? lim : it->second;
    };
    std::vector<std::string> table_configs;
    for (const std::string& p : all) table_configs.push_back(p);
    auto with = [&](const std::string& preset, auto set) {
      Variant x{preset, find_preset(preset)->variants, false};
      set(x.v);
      table_configs.push_back(x.label());
    };
    with("seed", [](SchemeVariants& v) { v.factors = MetricFactors::Exact; });
    with("seed", [](SchemeVariants& v) { v.drift = DriftVariant::Geodesic, v.factors = MetricFactors::Exact; });
    with("BAOAB", [](SchemeVariants& v) { v.drift = DriftVariant::Seed; });
    with("BAOAB", [](SchemeVariants& v) { v.drift = DriftVariant::Exp; });
    with("BAOAB", [](SchemeVariants& v) { v.drift = DriftVariant::Euclidean; });
    // Rotation variants matter only where there is a curl: their own table, on the curl fields.
    std::vector<std::string> rotation_configs;
    for (const std::string& p : {std::string("BAOAB"), std::string("seed")})
      for (RotationVariant r : kRotations) {
        Variant x{p, find_preset(p)->variants, false};
        x.v.rotation = r;
        x.is_default = r == x.v.rotation && r == find_preset(p)->variants.rotation;
        rotation_configs.push_back(x.label());
      }
    {
      CsvHeader th = header;
      th.extra.emplace_back("digits", "2");
      std::vector<std::string> cols = {"scheme", "converges_to"};
      for (const FieldCase& fc : cfg.fields) cols.push_back(fc.key);
      CsvWriter t(out.path("table_orders.csv"), th, cols);
      for (const std::string& c : table_configs) {
        const std::string lim = limit_of(c);
        std::vector<Cell> row = {c, lim == "none" ? "none (nearest: " + shown_system("harmonic", c, lim) + ")" : lim};
        for (const FieldCase& fc : cfg.fields) {
          const auto it = converges_to.find({fc.key, c});
          row.push_back(it == converges_to.end() ? Cell(std::nan("")) : order_cell(fc.key, c, shown_system(fc.key, c, lim)));
        }
        t.row(row);
      }
      t.close();
    }
    {
      CsvHeader th = header;
      th.extra.emplace_back("digits", "2");
      std::vector<std::string> cols = {"scheme", "converges_to"};
      for (const FieldCase& fc : cfg.fields)
        if (fields[&fc - cfg.fields.data()]->has_curl()) cols.push_back(fc.key);
      CsvWriter t(out.path("table_rotation_orders.csv"), th, cols);
      for (const std::string& c : rotation_configs) {
        const std::string lim = limit_of(c);
        std::vector<Cell> row = {c, lim == "none" ? "none (nearest: " + shown_system("curl_one", c, lim) + ")" : lim};
        for (size_t f = 0; f < nf; ++f)
          if (fields[f]->has_curl()) row.push_back(order_cell(cfg.fields[f].key, c, shown_system(cfg.fields[f].key, c, lim)));
        t.row(row);
      }
      t.close();
    }

    // Summary.
    Summary sum;
    auto o_of = [&](const std::string& field, const std::string& config, const std::string& system) {
      return order_of(field, config, system);
    };
    auto err_of = [&](const std::string& field, const std::string& config, const std::string& system) {
      for (const OrderRow& o : orders)
        if (o.field == field && o.config == config && o.system == system) return o.error_finest;
      return std::nan("");
    };
    // Median settled order of a configuration against a system over the analytic fields, with the
    // largest standard error among the fields' orders (NaN where no field has a settled order).
    struct Median {
      double order = std::nan(""), se_max = std::nan("");
    };
    auto median_settled = [&](const std::string& config, const std::string& system) {
      std::vector<double> v;
      Median m;
      for (const FieldCase& fc : cfg.fields)
        if (!fc.world_model) {
          const SettledOrder o = settled_of(fc.key, config, system);
          if (!o.reported()) continue;
          v.push_back(o.order);
          m.se_max = std::isnan(m.se_max) ? o.order_se : std::max(m.se_max, o.order_se);
        }
      if (v.empty()) return m;
      std::sort(v.begin(), v.end());
      m.order = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
      return m;
    };
    // An order key printed to the digits its error supports, and its error as key_se.
    auto add_order = [](auto& to, const std::string& key, double order, double se, const std::string& what) {
      to.add(key, order, what, supported_digits(order, se));
      to.add(key + "_se", se, "standard error of " + key + " (largest over the fields for a median)", error_digits(se));
    };
    auto add_median = [&](const std::string& key, const std::string& config, const std::string& system,
                          const std::string& what) {
      const Median m = median_settled(config, system);
      add_order(sum, key, m.order, m.se_max, what);
    };
    // Median least-squares slope of a configuration against a system over the analytic fields
    // (for systems it does not converge to: the slope only says that the error does not fall).
    auto median_order = [&](const std::string& config, const std::string& system) {
      std::vector<double> v;
      for (const FieldCase& fc : cfg.fields)
        if (!fc.world_model) {
          const double o = o_of(fc.key, config, system);
          if (std::isfinite(o)) v.push_back(o);
        }
      if (v.empty()) return std::nan("");
      std::sort(v.begin(), v.end());
      return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
    };
    const std::string seed_exact = table_configs[all.size()];
    const std::string seed_geo = table_configs[all.size() + 1];
    const std::string baoab_seed_drift = table_configs[all.size() + 2];
    const std::string baoab_naive = rotation_configs[4];
    const int kmax = cfg.k_max;
    // The configuration the paper's method paragraph quotes.
    sum.add("gamma", cfg.gamma, "friction of the runs (T_c = 0)", 3);
    sum.add("t_end", cfg.t_end, "final time on the analytic fields", 3);
    sum.add("wm_t_end", cfg.wm_t_end, "final time on the world model", 3);
    sum.add("k_min", cfg.k_min, "coarsest step exponent k (h = 2^-k)", 3);
    sum.add("wm_k_max", cfg.wm_k_max, "finest step exponent on the world model", 3);
    sum.add("dim", cfg.dim, "dimension of the analytic fields", 3);
    sum.add("batch", cfg.batch, "initial conditions per analytic field", 3);
    sum.add("wm_batch", cfg.wm_batch, "initial conditions on the world model", 3);
    sum.add("wm_beta_scale", cfg.wm_beta_scale, "multiplier of a world model's own beta_curl where the sweep does not resolve it", 3);
    sum.add("wm_resolved_turn", cfg.wm_resolved_turn,
            "largest rotation per finest step (rad) of the own curl at which a world model runs at its own beta_curl", 3);
    sum.add("rtol", cfg.rtol, "relative tolerance of the references", 2);
    sum.add("atol", cfg.atol, "absolute tolerance of the references", 2);
    sum.add("fit_h_max", cfg.fit_h_max, "slopes are fitted over h up to this", 3);
    sum.add("fit_floor_factor", cfg.fit_floor_factor, "slopes use errors above this multiple of the reference floor", 3);
    sum.add("settle_tolerance", cfg.settle_tolerance,
            "the settled window's halving orders lie within this of their median (fit.hpp settled_order)", 3);
    sum.add("h_finest", std::ldexp(1.0, -kmax), "finest step on the analytic fields", 3);
    sum.add("k_finest", kmax, "finest step exponent k (h = 2^-k) on the analytic fields", 3);
    for (const std::string& p : {std::string("BAOAB"), std::string("ABOBA"), std::string("OBABO"), std::string("BABO"),
                                 std::string("VV"), std::string("BAOAB-strang")}) {
      std::string key = p;
      std::replace(key.begin(), key.end(), '-', '_');
      std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::tolower(c); });
      add_median(key + "_order", p, "hamiltonian",
                 p + ": median settled-window order against the Hamiltonian model over the analytic fields");
    }
    sum.add("vv_slope", median_order("VV", "hamiltonian"),
            "VV: median least-squares slope against the Hamiltonian model with friction, which it does not converge to", 3);
    add_median("vv_frictionless_order", "VV", "hamiltonian-frictionless",
               "VV: median settled-window order against the frictionless Hamiltonian model");
    sum.add("seed_limit", limit_of("seed"), "the system the seed preset converges to (analytic fields)");
    // The seed step with the reference factors: the error against its nearest system is smallest at
    // some h and grows like 1/h below it (the O(1e-5) epsilons of every step accumulate).
    auto seed_curve = [&](const std::string& field) {
      const std::string sys = shown_system(field, "seed", converges_to.at({field, "seed"}));
      double best_e = 1e300, best_h = 0, finest_order = 0;
      for (const OrderRow& o : orders)
        if (o.field == field && o.config == "seed" && o.system == sys) finest_order = o.order_finest;
      const size_t i0 = [&] {
        for (size_t i = 0; i < items.size(); ++i)
          if (cfg.fields[items[i].field].key == field && items[i].var.label() == "seed") return i;
        return items.size();
      }();
      const size_t f = items[i0].field;
      const Reference& r = refs[f * kSystems.size() + size_t(std::find_if(kSystems.begin(), kSystems.end(), [&](const System& x) { return x.name == sys; }) - kSystems.begin())];
      for (size_t j = 0; j < runs[i0].z.size(); ++j) {
        const double e = (runs[i0].z[j] - r.z).rowwise().norm().maxCoeff();
        if (e < best_e) best_e = e, best_h = std::ldexp(1.0, -(cfg.k_min + int(j)));
      }
      return std::make_tuple(best_h, best_e, finest_order);
    };
    {
      const auto [h_min, e_min, o_fin] = seed_curve("harmonic");
      sum.add("seed_best_h", h_min, "seed (reference factors), harmonic field: the h of the smallest error", 3);
      sum.add("seed_best_error", e_min, "seed (reference factors), harmonic field: the smallest error over h", 3);
      sum.add("seed_finest_halving_order", o_fin, "seed (reference factors), harmonic field: order of the finest halving", 3);
      sum.add("seed_nearest", shown_system("harmonic", "seed", "none"), "the system the seed preset comes closest to");
      // The reference's Mobius epsilon shrinks z by 1 / (1 + eps) in each of the two drifts per
      // step: after t / h steps an error of about 2 eps |z| t / h.
      size_t hf = 0;
      for (size_t f = 0; f < nf; ++f)
        if (cfg.fields[f].key == "harmonic") hf = f;
      const double zmax = refs[hf * kSystems.size()].z.rowwise().norm().maxCoeff();
      sum.add("mobius_eps", geom::kMobiusEps, "the epsilon in the denominator of the reference's Mobius addition", 2);
      sum.add("seed_eps_prediction", 2 * geom::kMobiusEps * zmax * cfg.t_end / std::ldexp(1.0, -cfg.k_max),
              "predicted seed error at the finest h from the Mobius epsilon alone (2 eps max|z| t / h)", 3);
    }
    sum.add("seed_harmonic_error_finest", err_of("harmonic", "seed", "stated-force1.5"),
            "seed (reference factors): harmonic-field error at the finest h against the stated model x1.5", 3);
    sum.add("seed_harmonic_error_coarse_ref", [&] {
      for (const OrderRow& o : orders)
        if (o.field == "harmonic" && o.config == "seed" && o.system == "stated-force1.5") return o.error_coarsest;
      return std::nan("");
    }(), "seed (reference factors): harmonic-field error at the coarsest h against the stated model x1.5", 3);
    sum.add("seed_exact_limit", limit_of(seed_exact), "the system the seed preset with exact factors converges to");
    add_median("seed_exact_order", seed_exact, limit_of(seed_exact),
               "seed with exact factors: median settled-window order against the system it converges to");
    sum.add("seed_exact_order_unscaled", median_order(seed_exact, "stated"),
            "seed with exact factors: median slope against the unscaled stated model", 3);
    sum.add("seed_exact_error_unscaled", err_of("harmonic", seed_exact, "stated"),
            "seed with exact factors: harmonic-field error at the finest h against the unscaled stated model", 3);
    sum.add("seed_geodesic_limit", limit_of(seed_geo), "the system seed with the geodesic drift converges to");
    add_median("seed_geodesic_order", seed_geo, limit_of(seed_geo),
               "seed with the geodesic drift and exact factors: median settled-window order against its limit");
    sum.add("baoab_seed_drift_limit", limit_of(baoab_seed_drift), "the system BAOAB with the seed drift converges to");
    add_median("baoab_seed_drift_order", baoab_seed_drift, limit_of(baoab_seed_drift),
               "BAOAB with the seed drift: median settled-window order against its limit");
    sum.add("baoab_seed_drift_order_hamiltonian", median_order(baoab_seed_drift, "hamiltonian"),
            "BAOAB with the seed drift: median slope against the Hamiltonian model", 3);
    {
      const SettledOrder o = settled_of("curl_multi", baoab_naive, "hamiltonian");
      add_order(sum, "baoab_naive_order_curl", o.order, o.order_se,
                "BAOAB with the naive rotation: settled-window order on the multi-plane curl field");
    }
    // Per world model (model_outputs.hpp: the default keeps its keys).
    sum.add("models", Index(models.size()), "world models the study ran on");
    for (size_t wf = 0; wf < nf; ++wf) {
      const FieldCase& fc = cfg.fields[wf];
      if (!fc.world_model) continue;
      const StudyModel& sm = models[size_t(&wm_of(fc) - wms.data())];
      const ModelConfig& mc = wm_of(fc).config();
      ModelSummary ws(sum, sm);
      ws.add("wm_dim", mc.latent_dim, "latent dimension of the world model", 3);
      ws.add("wm_beta_curl", betas[wf], "beta_curl of the world-model runs (its own, or its own times wm_beta_scale)", 3);
      ws.add("wm_beta_multiplier", beta_multipliers[wf],
             "multiplier of the model's own beta_curl in these runs (1: own; wm_beta_scale: own curl not resolved)", 3);
      if (mc.use_boris) {
        // Stiffness of the model's own curl (curl_rate over the world-model start states), and the
        // h at which its rotation angle per step, rate * h, is 0.1.
        const double rate = own_rates[wf];
        ws.add("wm_own_curl_rate", rate, "largest gyration rate |beta lambda^-2 F|_2 of the model's own curl at the start states", 3);
        ws.add("wm_own_curl_h", 0.1 / rate, "the h at which the model's own curl turns p by 0.1 rad per step", 3);
        ws.add("wm_own_curl_angle_dt", rate * mc.dt, "rotation angle per step at the model's own beta_curl and dt", 3);
      }
      {
        // The settled window's order, and beside it the least-squares slope over the whole fit
        // window that the study reported before (2.14 for the default: pre-asymptotic halvings).
        const SettledOrder o = settled_of(fc.key, "BAOAB", "hamiltonian");
        add_order(ws, "baoab_wm_order", o.order, o.order_se,
                  "BAOAB: settled-window order against the Hamiltonian model on the world model");
        ws.add("baoab_wm_order_status", std::string(to_string(o.status)), "BAOAB on the world model: the order's status");
        ws.add("baoab_wm_window_h_min", o.h_min, "BAOAB on the world model: finest h of the settled window", 3);
        ws.add("baoab_wm_window_h_max", o.h_max, "BAOAB on the world model: coarsest h of the settled window", 3);
        ws.add("baoab_wm_order_lsq", o_of(fc.key, "BAOAB", "hamiltonian"),
               "BAOAB on the world model: least-squares slope over the whole fit window (h <= fit_h_max)", 3);
        const SettledOrder so = settled_of(fc.key, "seed", shown_system(fc.key, "seed", converges_to.at({fc.key, "seed"})));
        ws.add("seed_wm_order_status", std::string(to_string(so.status)),
               "seed (reference factors) on the world model: the order's status against its nearest system");
      }
      ws.add("seed_wm_error_finest_stated_scaled", err_of(fc.key, "seed", "stated-force1.5"),
             "seed: world-model error at the finest h against the stated model with force x1.5", 3);
      const auto [wh, we, wo] = seed_curve(fc.key);
      ws.add("seed_wm_best_h", wh, "seed (reference factors), world model: the h of the smallest error", 3);
      ws.add("seed_wm_best_error", we, "seed (reference factors), world model: the smallest error over h", 3);
      ws.add("seed_wm_finest_halving_order", wo, "seed (reference factors), world model: order of the finest halving", 3);
      {
        const SettledOrder o = settled_of(fc.key, baoab_naive, "hamiltonian");
        add_order(ws, "baoab_naive_order_wm", o.order, o.order_se,
                  "BAOAB with the naive rotation: settled-window order on the world model");
      }
    }
    double floor_max = 0;
    for (size_t f = 0; f < nf; ++f)
      for (size_t s = 0; s < kSystems.size(); ++s) floor_max = std::max(floor_max, refs[f * kSystems.size() + s].floor);
    sum.add("reference_floor", floor_max, "largest |z| difference between cvode-adams and arkode-erk references", 2);
    // The count the key had with one model: the analytic fields and the default model's field
    // (each further model adds as many as the default's); every pair run is configurations_all.
    Index default_pairs = 0;
    for (const Item& it : items)
      default_pairs += !cfg.fields[it.field].world_model || cfg.fields[it.field].model == "default";
    sum.add("configurations", default_pairs, "scheme configurations x fields run");
    sum.add("configurations_all", Index(items.size()), "scheme configurations x fields run, every world model's field included");
    sum.add("class_two_configs", n_class2, "configurations of order 2 (within 0.15) on every analytic field");
    sum.add("class_one_configs", n_class1, "configurations of order 1 (within 0.15) on every analytic field");
    sum.add("class_none_configs", n_none, "configurations that converge to no system on any analytic field");
    sum.add("class_other_configs", n_other, "configurations in none of these classes");
    sum.add("class_rule_exceptions", n_exceptions,
            "configurations whose class differs from the rule: order 2 iff symmetric, consistent, geodesic drift, "
            "rotation not naive, exact factors; no limit iff the reference Mobius epsilon acts");
    // Work-precision (issue 15 part 3): every preset with its own variants, error against the
    // system it converges to (the nearest one where it converges to none, as in presets_<field>)
    // against the field evaluations of the run (force and curl, the stepper's counters; a batch
    // evaluation counts once). Deterministic, so the CSV holds no CPU times (`cwm compare`
    // measures those). The summary gives the evaluations needed for a fixed error.
    const double wp_target = 1e-6, wp_target_wm = 1e-4;
    {
      CsvWriter wcsv(out.path("work_precision.csv"), header,
                     {"field", "config", "system", "converges", "k", "h", "steps", "error", "force_evals", "curl_evals",
                      "field_evals"});
      std::map<std::pair<std::string, std::string>, std::pair<std::vector<double>, std::vector<double>>> curves;
      for (size_t i = 0; i < items.size(); ++i) {
        const Item& it = items[i];
        if (!it.var.is_default) continue;
        const std::string& key = cfg.fields[it.field].key;
        const std::string lim = converges_to.at({key, it.var.preset}), sys = shown_system(key, it.var.preset, lim);
        const size_t si = size_t(std::find_if(kSystems.begin(), kSystems.end(), [&](const System& x) { return x.name == sys; }) -
                                 kSystems.begin());
        const Reference& r = refs[it.field * kSystems.size() + si];
        auto& [errs, evals] = curves[{key, it.var.preset}];
        for (size_t j = 0; j < runs[i].z.size(); ++j) {
          const double e = strong_error(runs[i].z[j], r.z);
          const long fe = runs[i].force_evals[j], ce = runs[i].curl_evals[j];
          wcsv.row({key, it.var.preset, sys, lim != "none", cfg.k_min + int(j), std::ldexp(1.0, -(cfg.k_min + int(j))),
                    runs[i].steps[j], e, fe, ce, fe + ce});
          errs.push_back(e), evals.push_back(double(fe + ce));
        }
      }
      wcsv.close();
      auto key_of = [](std::string k) {
        std::replace(k.begin(), k.end(), '-', '_');
        std::transform(k.begin(), k.end(), k.begin(), [](unsigned char c) { return std::tolower(c); });
        return k;
      };
      sum.add("wp_target", wp_target, "work-precision: the error for which the analytic-field evaluations are given", 2);
      sum.add("wp_target_wm", wp_target_wm, "work-precision: the error for which the world-model evaluations are given", 2);
      for (const std::string& p : all) {
        const auto c = curves.find({"harmonic", p});
        if (c == curves.end()) continue;
        const double ev = cost_at_error(c->second.first, c->second.second, wp_target);
        if (std::isfinite(ev))
          sum.add("wp_" + key_of(p) + "_evals", ev,
                  p + ": field evaluations per trajectory for error wp_target on the harmonic field (log-log interpolated)", 3);
      }
      for (size_t wf = 0; wf < nf; ++wf) {
        const FieldCase& fc = cfg.fields[wf];
        if (!fc.world_model) continue;
        ModelSummary ws(sum, models[size_t(&wm_of(fc) - wms.data())]);
        for (const std::string& p : all) {
          const auto c = curves.find({fc.key, p});
          if (c == curves.end()) continue;
          const double ev = cost_at_error(c->second.first, c->second.second, wp_target_wm);
          if (std::isfinite(ev))
            ws.add("wp_" + key_of(p) + "_evals_wm", ev,
                   p + ": field evaluations per trajectory for error wp_target_wm on the world model (log-log interpolated)", 3);
        }
      }
    }
    sum.write(out, header);
    // The paper's side-by-side table of the world models (each at the beta of its wm_beta_multiplier).
    write_models_table(out.path("table_models.csv"), header, sum, models,
                       {{"beta multiplier", "wm_beta_multiplier"},
                        {"own curl rate", "wm_own_curl_rate"},
                        {"rad per step at own beta and dt", "wm_own_curl_angle_dt"},
                        {"h for 0.1 rad per step", "wm_own_curl_h"},
                        {"BAOAB order", "baoab_wm_order"},
                        {"BAOAB naive-rotation order", "baoab_naive_order_wm"},
                        {"seed: smallest error", "seed_wm_best_error"}});

    // Figures, drawn from the staged CSVs.
    const fs::path ecsv_path = out.path("errors.csv");
    const double h_ref = 0.0625;
    auto e_at = [&](const std::string& field, const std::string& config, const std::string& system) {
      const CsvTable t = CsvTable::read(ecsv_path).where("field", field).where("config", config).where("system", system);
      const std::vector<double> h = t.numbers("h"), e = t.numbers("error");
      double best = e.front(), dist = 1e300;
      for (size_t i = 0; i < h.size(); ++i)
        if (std::abs(std::log(h[i] / h_ref)) < dist) dist = std::abs(std::log(h[i] / h_ref)), best = e[i];
      return best;
    };
    for (size_t f = 0; f < nf; ++f) {
      const std::string& key = cfg.fields[f].key;
      Figure fig = error_figure(cfg.fields[f].world_model
                                    ? "presets vs their limits; " + wm_conditions(cfg, cfg.fields[f].model, beta_multipliers[f])
                                    : "presets (default variants) on " + fields[f]->name() +
                                          ", each against the system it converges to",
                                ecsv_path);
      for (const std::string& p : all) {
        const std::string lim = converges_to.at({key, p}), sys = shown_system(key, p, lim);
        fig.series.push_back({ecsv_path, "h", "error", {{"field", key}, {"config", p}, {"system", sys}}, "",
                              p + " vs " + sys + (lim == "none" ? " (no convergence)" : ""), Style::linespoints});
      }
      add_slopes(fig, h_ref, e_at(key, "BAOAB", "hamiltonian") * 4);
      render(fig, out.path("presets_" + key));
    }
    {
      Figure fig = error_figure("seed preset against three continuous systems with friction (harmonic field)", ecsv_path);
      for (const std::string& c : {std::string("seed"), seed_exact})
        for (const System& s : kSystems)
          if (!s.frictionless && s.name != "hamiltonian") fig.series.push_back({ecsv_path, "h", "error", {{"field", "harmonic"}, {"config", c}, {"system", s.name}}, "",
                                c + " vs " + s.name, Style::linespoints});
      add_slopes(fig, h_ref, e_at("harmonic", seed_exact, "stated-force1.5") * 2);
      fig.key = "bottom right";
      render(fig, out.path("seed_systems"));
    }
    for (const std::string sys : {"hamiltonian", "stated"}) {
      Figure fig = error_figure("BAOAB with each drift variant (harmonic field), against the " + sys + " model", ecsv_path);
      for (DriftVariant d : kDrifts) {
        Variant x{"BAOAB", find_preset("BAOAB")->variants, false};
        x.v.drift = d;
        x.is_default = d == find_preset("BAOAB")->variants.drift;
        fig.series.push_back({ecsv_path, "h", "error", {{"field", "harmonic"}, {"config", x.label()}, {"system", sys}}, "",
                              "drift " + to_string(d), Style::linespoints});
      }
      add_slopes(fig, h_ref, e_at("harmonic", "BAOAB", "hamiltonian") * 4);
      render(fig, out.path("drifts_" + sys));
    }
    std::vector<std::string> rotation_fields = {"curl_multi"};
    for (const FieldCase& fc : cfg.fields)
      if (fc.world_model) rotation_fields.push_back(fc.key);
    for (const std::string& field : rotation_fields) {
      Figure fig = error_figure(is_world_model(field)
                                    ? "BAOAB rotations vs hamiltonian; " + wm_conditions(cfg, field_case(field).model, beta_multipliers[size_t(&field_case(field) - cfg.fields.data())])
                                    : "BAOAB with each rotation variant (" + field + "), against the Hamiltonian model",
                                ecsv_path);
      for (RotationVariant r : kRotations) {
        Variant x{"BAOAB", find_preset("BAOAB")->variants, false};
        x.v.rotation = r;
        x.is_default = r == find_preset("BAOAB")->variants.rotation;
        fig.series.push_back({ecsv_path, "h", "error", {{"field", field}, {"config", x.label()}, {"system", "hamiltonian"}},
                              "", "rotation " + to_string(r), Style::linespoints});
      }
      add_slopes(fig, h_ref, e_at(field, "BAOAB", "hamiltonian") * 4);
      render(fig, out.path("rotations_" + field));
    }
    // Work-precision diagrams: error on x, field evaluations on y (WorkPrecisionSet's axes).
    for (size_t f = 0; f < nf; ++f) {
      const std::string& key = cfg.fields[f].key;
      const fs::path wp = out.path("work_precision.csv");
      Figure fig;
      fig.title = cfg.fields[f].world_model ? "work-precision; " + wm_conditions(cfg, cfg.fields[f].model, beta_multipliers[f])
                                            : "work-precision: presets on " + fields[f]->name() + ", T_c = 0";
      fig.x = {"error max_b |z_h(t_end) - z_ref(t_end)| against the system each converges to", "dimensionless", true, {}, {}};
      fig.y = {"field evaluations per trajectory", "", true, {}, {}};
      fig.key = "top right";
      fig.distinct_markers = true;
      for (const std::string& p : all)
        fig.series.push_back({wp, "error", "field_evals", {{"field", key}, {"config", p}}, "", p, Style::linespoints});
      render(fig, out.path("work_precision_" + key));
    }
    for (const auto& name : out.commit()) std::cout << (opt.out_dir / name).string() << '\n';
  });
}
