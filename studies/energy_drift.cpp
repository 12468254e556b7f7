// energy_drift: does each scheme keep the energy error bounded over long times?
//
// Part 1 (analytic fields). Without friction and noise (gamma = 0, T_c = 0) and with force =
// grad Phi, the Hamiltonian continuous model conserves H = Phi + 1/2 lambda^-2 |p|^2 (exact
// metric; the curl does no work because p . F p = 0). Every scheme runs 10^5 steps; after every
// step the energy error |H(t) - H(0)| is taken (max over the batch), its running maximum (the
// envelope) is recorded at log-spaced times, and the envelope's growth exponent is the
// least-squares slope of log envelope against log t over the last decades (0 for a bounded
// error, 1/2 for a random walk, 1 for a linear drift). A second sweep runs the presets at
// several h on one field to read how the size of the error scales with h. For the seed preset,
// whose 1.5 h of kick per step makes it consistent with force x 1.5 (convergence study), the
// error of H_1.5 = 1.5 Phi + 1/2 lambda^-2 |p|^2 is recorded as well.
//
// The confining field "drive_confining" is the design's analytic drive with the sign the design
// text describes (pulling toward the centre: alpha < 0, Phi = 2|alpha| atanh|z|). With the
// reference's sign (alpha > 0) Phi decreases without bound toward the boundary and a frictionless
// particle reaches the projection radius 0.99 within a few time units, after which H means nothing.
//
// Part 2 (world models, fixed chart weights and action; every model of results/model/models.json
// or --models, from the same start states: fields `world_model` and `world_model_design_sign` for
// the default, the same with `_<model>` appended for the others). The design monitors
// E = Phi_eff + 1/2 g_inv(z) |p|^2 (g_inv as in REFERENCE.md 4). Along the exact Hamiltonian flow
//     dE/dt = g p . (grad Phi_eff - force) + g p . u,
// so E changes through the mismatch between the force head and grad Phi_eff (REFERENCE.md 7.6) and
// through the work of the control u; neither is an integration error. The study records E and,
// at the same log-spaced times, the relative mismatch |force - grad Phi_eff| / |force| with
// grad Phi_eff from forward-mode ceres::Jet (fits/conservativity_defect.hpp), and in a dense
// window at the start integrates both power terms step by step to show how much of the observed
// change of E they account for.
//
// The same runs with the exact conservative force (`world-model:force=exact`, the gradient of
// Phi_eff by the heads' reverse passes, REFERENCE-v2.md 3) separate the two causes of E's change
// that the direct heads mix (issue 15): `world_model_exact` (and its design-sign twin) swaps only
// the force, so the mismatch term is gone and E changes through the control's work, the
// projection clamp and the scheme's error; `world_model_exact_uncontrolled` also drops the
// control, which leaves a conservative Hamiltonian system whose E a palindromic scheme keeps
// bounded until a sample reaches the clamp. Every run records the fraction of sample-steps at
// the clamp and the largest |E - E0| before each sample's first clamp beside the overall one.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <set>

#include "common/config_table.hpp"
#include "common/csv.hpp"
#include "common/energy_envelope.hpp"
#include "common/figure.hpp"
#include "common/fit.hpp"
#include "common/model_outputs.hpp"
#include "common/output_dir.hpp"
#include "common/distributed_for.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "common/provenance.hpp"
#include "common/start_states.hpp"
#include "common/study_cli.hpp"
#include "common/summary.hpp"
#include "integrators/fields/field_spec.hpp"
#include "grad/world_model_spec.hpp"
#include "integrators/fits/conservativity_defect.hpp"
#include "integrators/fits/model_targets.hpp"
#include "random/noise.hpp"
#include "integrators/schemes/presets.hpp"
#include "integrators/schemes/integrate.hpp"
#include "integrators/substeps/variant_names.hpp"
#include "model/model_io.hpp"

namespace {

using namespace cwm;
using namespace cwm::study;
namespace fs = std::filesystem;

struct FieldCase {
  std::string key, spec;
};
void to_json(nlohmann::json& j, const FieldCase& c) { j = {{"key", c.key}, {"spec", c.spec}}; }

struct Config {
  std::vector<FieldCase> fields = {
      {"harmonic", "harmonic:omega=2"},
      {"drive_confining", "hyperbolic-drive:alpha=-0.5"},
      {"double_well", "double-well:a=4,b=0.5+harmonic:omega=2"},
      {"curl_one", "harmonic:omega=2+rank2-curl:s=2"},
      {"curl_multi", "harmonic:omega=2+multiplane-curl:s=2,planes=2"},
  };
  int dim = 4, batch = 8;
  double h = 0.01;
  long steps = 100000;
  std::vector<double> h_scan = {0.04, 0.02, 0.01, 0.005};
  std::string h_scan_field = "curl_multi";
  double beta_curl = 1.0;
  double r_min = 0.2, r_max = 0.5, speed = 0.4;
  int per_decade = 20;          // recorded points per decade of steps
  double fit_decades = 2;       // growth exponent fitted over the last decades of t
  // World model.
  std::string models;           // default: every model of results/model/models.json
  int wm_batch = 4;
  long wm_steps = 100000;
  int wm_chart = -1;
  double wm_action = 0.5;
  long wm_dense = 1000;         // steps of the dense power-balance window
  double wm_r_min = 0.2, wm_r_max = 0.5, wm_speed = 0.2;

  ConfigTable table() {
    return ConfigTable()
        .value("fields", fields)
        .value("dim", dim)
        .value("batch", batch)
        .option("h", h, "step size of the main sweep", CLI::PositiveNumber)
        .option("steps", steps, "steps per analytic run", CLI::PositiveNumber)
        .value("h_scan", h_scan)
        .value("h_scan_field", h_scan_field)
        .value("beta_curl", beta_curl)
        .constant("gamma", 0.0)
        .constant("T_c", 0.0)
        .value("r_min", r_min)
        .value("r_max", r_max)
        .value("speed", speed)
        .value("per_decade", per_decade)
        .value("fit_decades", fit_decades)
        .models("models", models)
        .value("wm_batch", wm_batch)
        .option("wm_steps", wm_steps, "steps per world-model run", CLI::PositiveNumber)
        .value("wm_chart", wm_chart)
        .value("wm_action", wm_action)
        .value("wm_dense", wm_dense)
        .value("wm_r_min", wm_r_min)
        .value("wm_r_max", wm_r_max)
        .value("wm_speed", wm_speed)
        .constant("min_length", 0.0);
  }
};

// ---- scheme configurations ----

struct Variant {
  std::string preset;
  SchemeVariants v;
  bool curl_only = false;  // a rotation variant: only meaningful on fields with a curl

  std::string label() const {
    const SchemeVariants d = find_preset(preset)->variants;
    std::string s, sep;
    if (v.drift != d.drift) s += sep + "drift=" + to_string(v.drift), sep = ";";
    if (v.rotation != d.rotation) s += sep + "rot=" + to_string(v.rotation), sep = ";";
    if (v.factors != d.factors) s += sep + "factors=" + to_string(v.factors), sep = ";";
    return s.empty() ? preset : preset + "[" + s + "]";
  }
};

std::vector<Variant> variants() {
  std::vector<Variant> out;
  for (const SchemePreset& p : scheme_presets()) out.push_back({p.name, p.variants});
  auto with = [&](const std::string& preset, auto set, bool curl_only = false) {
    Variant x{preset, find_preset(preset)->variants, curl_only};
    set(x.v);
    out.push_back(x);
  };
  with("seed", [](SchemeVariants& v) { v.factors = MetricFactors::Exact; });
  with("BAOAB", [](SchemeVariants& v) { v.drift = DriftVariant::Seed; });
  with("BAOAB", [](SchemeVariants& v) { v.drift = DriftVariant::Exp; });
  with("BAOAB", [](SchemeVariants& v) { v.drift = DriftVariant::Euclidean; });
  with("BAOAB", [](SchemeVariants& v) { v.rotation = RotationVariant::BorisReference; }, true);
  with("BAOAB", [](SchemeVariants& v) { v.rotation = RotationVariant::Naive; }, true);
  return out;
}

// ---- helpers ----

// g_inv and record_steps: common/energy_envelope.hpp.

// The variant's stepper without friction and noise (gamma = 0, T_c = 0): both parts measure how
// well a scheme keeps the energy that this flow conserves.
Stepper<double> frictionless_stepper(const Variant& var, double h, double beta) {
  StepParams par;
  par.h = h;
  par.gamma = 0.0;
  par.T_c = 0.0;
  par.beta_curl = beta;
  apply_variants(par, var.v);
  return Stepper<double>(find_preset(var.preset)->scheme(), par);
}

// ---- part 1: analytic fields ----

// The envelope and its growth exponent: common/energy_envelope.hpp (shared with `cwm compare`).
using Trace = EnergyTrace;

Trace run_analytic(const Variant& var, const Field<double>& field, const Start& s, double h, long n, double beta,
                   int per_decade, double fit_decades) {
  Stepper<double> stepper = frictionless_stepper(var, h, beta);
  return energy_trace(stepper, field, s, h, n, per_decade, fit_decades);
}

// ---- part 2: the world model ----

struct WmTrace {
  std::vector<long> step;
  std::vector<Mat<double>> z, p, force, control;  // at the recorded steps
  std::vector<double> E_err_max, E_err_mean, r_max;
  // Dense window: per step, the two power terms and E (mean over the batch).
  std::vector<Mat<double>> dz, dp, dforce, dcontrol;
  std::vector<Vec<double>> dE;
  Vec<double> E0;
  long clamp_events = 0;       // steps x samples at the projection radius
  double E_err_max_before_clamp = 0;  // largest finite |E - E0| at the recorded steps before that sample's first clamp
  long first_clamp = -1;       // first step with a sample at the projection radius (-1: never)
  long first_nonfinite = -1;   // first step with a non-finite energy (-1: never)
  CWM_CODEC_FIELDS(step, z, p, force, control, E_err_max, E_err_mean, r_max, dz, dp, dforce, dcontrol, dE, E0,
                   clamp_events, E_err_max_before_clamp, first_clamp, first_nonfinite)
};

WmTrace run_world_model(const Variant& var, const Field<double>& field, const Start& s, double h, long n, double beta,
                        int per_decade, long dense) {
  Stepper<double> stepper = frictionless_stepper(var, h, beta);
  ZeroNoise<double> noise;
  Mat<double> z = s.z0, p = s.p0;
  const Index B = z.rows();
  WmTrace tr;
  auto energy = [&](const Mat<double>& phi) {
    Vec<double> E(B);
    for (Index b = 0; b < B; ++b) E(b) = phi(b, 0) + 0.5 * g_inv(z.row(b).squaredNorm()) * p.row(b).squaredNorm();
    return E;
  };
  {
    const FieldValues<double>& v = stepper.values(z, field);
    tr.E0 = energy(v.phi);
    tr.dz.push_back(z), tr.dp.push_back(p), tr.dforce.push_back(v.force), tr.dcontrol.push_back(v.control);
    tr.dE.push_back(tr.E0);
  }
  const std::vector<long> rec = record_steps(n, per_decade);
  size_t next = 0;
  std::vector<bool> clamped(size_t(B), false);  // per sample: has it reached the projection radius yet
  integrate(stepper, z, p, field, noise, n, [&](const StepState<double>& st) {
    const long i = st.step;
    const Vec<double> E = energy(st.phi());
    for (Index b = 0; b < B; ++b) {
      if (z.row(b).norm() >= geom::kProjectRadius * (1 - 1e-12)) {
        ++tr.clamp_events;
        clamped[size_t(b)] = true;
        if (tr.first_clamp < 0) tr.first_clamp = i;
      }
    }
    if (tr.first_nonfinite < 0 && !E.allFinite()) tr.first_nonfinite = i;
    const bool record = next < rec.size() && rec[next] == i;
    if (i <= dense || record) {
      const FieldValues<double>& v = st.values();  // cached: no extra evaluation
      if (i <= dense) {
        tr.dz.push_back(z), tr.dp.push_back(p), tr.dforce.push_back(v.force), tr.dcontrol.push_back(v.control);
        tr.dE.push_back(E);
      }
      if (record) {
        double emax = 0, emean = 0, rmax = 0;
        for (Index b = 0; b < B; ++b) {
          const double e = std::abs(E(b) - tr.E0(b));
          // At the recorded steps, as E_err_max: the two maxima are taken over the same steps.
          if (!clamped[size_t(b)] && std::isfinite(e)) tr.E_err_max_before_clamp = std::max(tr.E_err_max_before_clamp, e);
          // NaN propagates on purpose: a non-finite energy is written as such, not as 0.
          emax = std::isnan(e) || std::isnan(emax) ? std::nan("") : std::max(emax, e);
          emean += e / double(B), rmax = std::max(rmax, z.row(b).norm());
        }
        tr.step.push_back(i), tr.E_err_max.push_back(emax), tr.E_err_mean.push_back(emean), tr.r_max.push_back(rmax);
        tr.z.push_back(z), tr.p.push_back(p), tr.force.push_back(v.force), tr.control.push_back(v.control);
        ++next;
      }
    }
  });
  return tr;
}

// Stacks a list of [B, D] matrices into one [n B, D].
Mat<double> stack(const std::vector<Mat<double>>& ms, Index D) {
  const Index B = ms.empty() ? 0 : ms.front().rows();
  Mat<double> out(B * Index(ms.size()), D);
  for (size_t i = 0; i < ms.size(); ++i) out.middleRows(Index(i) * B, B) = ms[i];
  return out;
}

Figure energy_figure(const std::string& title) {
  Figure f;
  f.title = title;
  f.x = {"time t", "time units", true, {}, {}};
  f.y = {"energy error max_b |H(t) - H(0)|", "energy units", true, {}, {}};
  f.key = "top left";
  return f;
}

// A field with its control part removed (the force and phi are the inner field's): with the
// exact force this is the conservative system whose E the flow conserves.
class UncontrolledField final : public ForwardingField<double> {
 public:
  using ForwardingField<double>::ForwardingField;
  void evaluate(const Mat<double>& z, FieldValues<double>& out) const override {
    inner().evaluate(z, out);
    out.control.setZero();
  }
  std::string name() const override { return inner().name() + " without control"; }
};

}  // namespace

int main(int argc, char** argv) {
  const RankSession ranks(argc, argv);
  Config cfg;
  const ConfigTable table = cfg.table();
  const StudyOptions opt = parse_cli(
      argc, argv, "energy_drift",
      "Long-time energy error |H(t) - H(0)| at gamma = 0, T_c = 0 for every scheme on analytic fields, and "
      "on the world model the monitored energy Phi_eff + 1/2 lambda^-2 |p|^2 beside the mismatch between "
      "the force head and grad Phi_eff",
      [&](CLI::App& app) { table.add_options(app); });
  return guarded("energy_drift", [&] {
    if (opt.quick) {
      cfg.steps = 5000;
      cfg.wm_steps = 300;
      cfg.wm_dense = 100;
      cfg.batch = 4;
      cfg.wm_batch = 2;
      cfg.h_scan = {0.04, 0.02};
      cfg.per_decade = 8;
      cfg.fit_decades = 1;
    }
    const std::vector<Variant> vars = variants();
    std::vector<std::unique_ptr<Field<double>>> fields;
    for (const FieldCase& fc : cfg.fields) fields.push_back(fields::make_field<double>(fc.spec, cfg.dim));
    const size_t nf = fields.size();
    std::vector<Start> starts;
    for (size_t f = 0; f < nf; ++f)
      starts.push_back(make_start(cfg.batch, cfg.dim, cfg.r_min, cfg.r_max, cfg.speed, derive_seed(opt.seed, f)));
    size_t scan_field = nf;
    for (size_t f = 0; f < nf; ++f)
      if (cfg.fields[f].key == cfg.h_scan_field) scan_field = f;
    if (scan_field == nf) throw InputError("energy_drift: h-scan field '" + cfg.h_scan_field + "' is not in the sweep");

    const std::vector<StudyModel> models = select_models(cfg.models);
    const size_t nmod = models.size();
    std::vector<WorldModel<double>> wmodels;  // filled before any field refers to one
    for (const StudyModel& m : models) wmodels.push_back(load_world_model(m.weights.string()));
    // Two fields per world model: as shipped, and with the analytic drive's sign flipped to the
    // design text's description (the sum with hyperbolic-drive:alpha=-2 alpha_potential turns
    // alpha dU into -alpha dU): the shipped drive ejects every frictionless trajectory to the
    // projection radius.
    std::vector<std::unique_ptr<fits::FixedContextModelField<double>>> model_fields;
    std::vector<std::unique_ptr<Field<double>>> exact_fields, uncontrolled_fields;
    std::vector<std::unique_ptr<fields::HyperbolicDriveField<double>>> flips;
    struct WmField {
      std::string key;     // the base name, plus the model's suffix
      std::string base;    // "world_model", "world_model_exact", ..., each also with "_design_sign"
      std::string prefix;  // of its summary keys: "wm", "wm_flip", "wm_exact", "wm_exact_flip", ...
      size_t model;        // index into models
      std::unique_ptr<Field<double>> field;
      const fields::AnalyticField<double>* extra;  // the analytic term added to the model, or null
      bool exact;          // the exact conservative force (one combined figure per model)
    };
    std::vector<WmField> wm_fields;
    fields::install_world_model_field<double>();
    // A model field as shipped and with the design sign of the drive.
    auto add_with_design_sign = [&](size_t k, const std::string& base, const std::string& prefix, const Field<double>& f,
                                    bool exact) {
      using View = ForwardingField<double>;  // a non-owning view, so fields are summed without copies
      wm_fields.push_back({model_name_of(models[k], base), base, prefix, k, std::make_unique<View>(f), nullptr, exact});
      std::vector<std::unique_ptr<Field<double>>> terms;
      terms.push_back(std::make_unique<View>(f));
      terms.push_back(std::make_unique<View>(*flips[k]));
      wm_fields.push_back({model_name_of(models[k], base + "_design_sign"), base + "_design_sign", prefix + "_flip", k,
                           std::make_unique<fields::SumField<double>>(std::move(terms)), flips[k].get(), exact});
    };
    for (size_t k = 0; k < nmod; ++k) {
      const ModelConfig& mc = wmodels[k].config();
      model_fields.push_back(std::make_unique<fits::FixedContextModelField<double>>(
          wmodels[k], fits::chart_weights_row(mc.num_charts, cfg.wm_chart),
          Mat<double>::Constant(1, mc.action_width(), cfg.wm_action)));
      // The same chart weights and action as the direct field, with the exact force.
      exact_fields.push_back(fields::make_field<double>(
          "world-model:weights=" + models[k].weights.string() +
              (cfg.wm_chart >= 0 ? ",chart=" + std::to_string(cfg.wm_chart) : std::string()) +
              ",action=" + fields::format_param(cfg.wm_action) + ",force=exact",
          mc.latent_dim));
      uncontrolled_fields.push_back(std::make_unique<UncontrolledField>(*exact_fields.back()));
      flips.push_back(std::make_unique<fields::HyperbolicDriveField<double>>(mc.latent_dim, -2.0 * mc.alpha_potential));
      add_with_design_sign(k, "world_model", "wm", *model_fields[k], false);
      add_with_design_sign(k, "world_model_exact", "wm_exact", *exact_fields[k], true);
      add_with_design_sign(k, "world_model_exact_uncontrolled", "wm_exact_free", *uncontrolled_fields[k], true);
    }
    const Start wm_start = make_start(cfg.wm_batch, wmodels.front().config().latent_dim, cfg.wm_r_min, cfg.wm_r_max,
                                      cfg.wm_speed, derive_seed(opt.seed, 1000));
    auto wm_beta = [&](const WmField& wf) {
      const ModelConfig& mc = wmodels[wf.model].config();
      return mc.use_boris ? mc.beta_curl : 0.0;
    };
    const std::vector<Variant> wm_vars = {{"seed", find_preset("seed")->variants}, {"BAOAB", find_preset("BAOAB")->variants}};

    // Items: main sweep (field x variant), h-scan (preset defaults x h), world model (variant).
    struct Item {
      int part;  // 0 main, 1 h-scan, 2 world model
      size_t field, var;
      double h;
    };
    std::vector<Item> items;
    for (size_t f = 0; f < nf; ++f)
      for (size_t v = 0; v < vars.size(); ++v)
        if (!vars[v].curl_only || fields[f]->has_curl()) items.push_back({0, f, v, cfg.h});
    const size_t n_presets = scheme_presets().size() + 1;  // the presets and seed with exact factors
    for (double h : cfg.h_scan)
      for (size_t v = 0; v < n_presets; ++v) items.push_back({1, scan_field, v, h});
    for (size_t f = 0; f < wm_fields.size(); ++f)
      for (size_t v = 0; v < wm_vars.size(); ++v) items.push_back({2, f, v, wmodels[wm_fields[f].model].config().dt});
    // The world-model runs are the longest: start them first.
    std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.part == 2 && b.part != 2; });

    Progress progress("energy_drift", items.size() + wm_fields.size() * wm_vars.size());
    std::vector<Trace> traces(items.size());
    std::vector<WmTrace> wm(items.size());
    distributed_for(items.size(), opt.threads, [&](size_t i) {
      const Item& it = items[i];
      if (it.part == 2)
        wm[i] = run_world_model(wm_vars[it.var], *wm_fields[it.field].field, wm_start, it.h, cfg.wm_steps,
                                wm_beta(wm_fields[it.field]), cfg.per_decade,
                                cfg.wm_dense);
      else
        traces[i] = run_analytic(vars[it.var], *fields[it.field], starts[it.field], it.h,
                                 it.part == 0 ? cfg.steps : cfg.steps, cfg.beta_curl, cfg.per_decade, cfg.fit_decades);
      progress.advance();
    }, [&](size_t i) { return std::tie(traces[i], wm[i]); });

    OutputDir out(opt.out_dir);
    nlohmann::json config = table.json();
    config["models"] = models_config(models);
    const CsvHeader header = make_header(opt, config);
    CsvWriter ecsv(out.path("energy.csv"), header,
                   {"part", "field", "config", "preset", "h", "step", "t", "error_max", "error_mean", "envelope",
                    "error_force1.5_max", "r_max"});
    CsvWriter gcsv(out.path("growth.csv"), header,
                   {"part", "field", "config", "preset", "h", "steps", "t_end", "envelope_final", "growth_exponent",
                    "r_max", "growth_exponent_se", "growth_points"});
    struct Key {
      int part;
      std::string field, config;
      double h;
      bool operator<(const Key& o) const { return std::tie(part, field, config, h) < std::tie(o.part, o.field, o.config, o.h); }
    };
    std::map<Key, const Trace*> by_key;
    for (size_t i = 0; i < items.size(); ++i) {
      const Item& it = items[i];
      if (it.part == 2) continue;
      const Trace& tr = traces[i];
      const std::string part = it.part == 0 ? "main" : "h_scan";
      const std::string label = vars[it.var].label();
      for (size_t j = 0; j < tr.step.size(); ++j)
        ecsv.row({part, cfg.fields[it.field].key, label, vars[it.var].preset, it.h, tr.step[j], double(tr.step[j]) * it.h,
                  tr.err_max[j], tr.err_mean[j], tr.envelope[j], tr.err15_max[j], tr.r_max[j]});
      gcsv.row({part, cfg.fields[it.field].key, label, vars[it.var].preset, it.h, cfg.steps, double(cfg.steps) * it.h,
                tr.envelope_final, tr.growth, tr.r_max_all, tr.growth_se, Index(tr.growth_points)});
      by_key[{it.part, cfg.fields[it.field].key, label, it.h}] = &tr;
    }
    ecsv.close();
    gcsv.close();

    // h-scaling of the final envelope, per preset: slope of log envelope against log h.
    CsvWriter scsv(out.path("h_scaling.csv"), header,
                   {"field", "config", "h_slope", "envelope_at_h_main", "h_slope_se", "h_slope_points"});
    std::map<std::string, double> h_slope, h_slope_se;
    for (size_t v = 0; v < n_presets; ++v) {
      std::vector<std::pair<double, double>> pts;
      for (double h : cfg.h_scan) {
        const Trace* t = by_key.at({1, cfg.h_scan_field, vars[v].label(), h});
        if (t->envelope_final > 0 && std::isfinite(t->envelope_final))
          pts.emplace_back(std::log10(h), std::log10(t->envelope_final));
      }
      h_slope[vars[v].label()] = pts.size() >= 2 ? (pts.size() == 2 ? (pts[1].second - pts[0].second) / (pts[1].first - pts[0].first)
                                                                    : fit_line(pts).slope)
                                                 : std::nan("");
      // The regression standard error (NaN with two points: a line through two has no residual).
      h_slope_se[vars[v].label()] = pts.size() > 2 ? fit_line(pts).slope_se : std::nan("");
      scsv.row({cfg.h_scan_field, vars[v].label(), h_slope[vars[v].label()],
                by_key.at({0, cfg.h_scan_field, vars[v].label(), cfg.h})->envelope_final, h_slope_se[vars[v].label()],
                Index(pts.size())});
    }
    scsv.close();

    // World model: grad Phi at the recorded points and in the dense window (one Jet pass per batch
    // of stacked states), the relative mismatch, and the power balance.
    // grad of the total potential (Phi_eff plus the analytic extra term) and the total analytic drive.
    auto gradients = [&](const WmField& wf, const Mat<double>& Z, Mat<double>& grad, Mat<double>& drive) {
      const WorldModel<double>& model = wmodels[wf.model];
      const ModelConfig& mc = model.config();
      const fields::HyperbolicDriveField<double> model_drive(mc.latent_dim, mc.alpha_potential);
      grad = fits::phi_eff_gradient(model, Z, fits::chart_weights_row(mc.num_charts, cfg.wm_chart));
      drive = model_drive.gradient(Z);
      if (wf.extra) grad += wf.extra->gradient(Z), drive += wf.extra->gradient(Z);
    };
    CsvWriter wcsv(out.path("world_model.csv"), header,
                   {"field", "config", "step", "t", "energy_error_max", "energy_error_mean", "mismatch_rel_rms",
                    "mismatch_rel_learned_rms", "mismatch_rms", "r_max"});
    CsvWriter pcsv(out.path("world_model_power.csv"), header,
                   {"field", "config", "step", "t", "energy_change", "mismatch_work", "control_work",
                    "predicted_change", "mismatch_power", "control_power"});
    struct WmSummary {
      double E_err_final = 0, E_err_max = 0, E_err_max_before_clamp = 0, clamp_fraction = 0, mismatch_rel = 0,
             mismatch_rel_learned = 0, dense_change = 0, dense_mismatch = 0, dense_control = 0, dense_residual = 0;
      long clamp_events = 0, first_clamp = -1, first_nonfinite = -1;
    };
    std::map<std::pair<size_t, std::string>, WmSummary> wms;  // (index of the field in wm_fields, config)
    for (size_t i = 0; i < items.size(); ++i) {
      if (items[i].part != 2) continue;
      const WmTrace& tr = wm[i];
      const WmField& wf = wm_fields[items[i].field];
      const ModelConfig& mc = wmodels[wf.model].config();
      const std::string label = wm_vars[items[i].var].label();
      const Index B = tr.E0.size();
      WmSummary ws;
      ws.clamp_events = tr.clamp_events, ws.first_clamp = tr.first_clamp, ws.first_nonfinite = tr.first_nonfinite;
      ws.E_err_max_before_clamp = tr.E_err_max_before_clamp;
      ws.clamp_fraction = double(tr.clamp_events) / (double(B) * double(cfg.wm_steps));
      // Recorded points (finite states only): |force - grad Phi| relative to |force| and to its
      // learned part |force - analytic drive|.
      std::vector<size_t> finite;
      for (size_t j = 0; j < tr.step.size(); ++j)
        if (tr.z[j].allFinite() && tr.p[j].allFinite() && tr.force[j].allFinite()) finite.push_back(j);
      std::vector<Mat<double>> zs, fs_;
      for (size_t j : finite) zs.push_back(tr.z[j]), fs_.push_back(tr.force[j]);
      Mat<double> G, A;
      const Mat<double> Z = stack(zs, mc.latent_dim), F = stack(fs_, mc.latent_dim);
      gradients(wf, Z, G, A);
      double rel_all = 0, learned_all = 0;
      size_t n_before_clamp = 0;
      for (size_t q = 0; q < finite.size(); ++q) {
        const size_t j = finite[q];
        double rel2 = 0, learned2 = 0, abs2 = 0;
        for (Index b = 0; b < B; ++b) {
          const Index r = Index(q) * B + b;
          const double m = (F.row(r) - G.row(r)).norm();
          rel2 += std::pow(m / std::max(F.row(r).norm(), 1e-300), 2) / double(B);
          learned2 += std::pow(m / std::max((F.row(r) - A.row(r)).norm(), 1e-300), 2) / double(B);
          abs2 += m * m / double(B);
        }
        // The run's mismatch statistics are taken before the first clamp, where the state is the model's.
        if (tr.first_clamp < 0 || tr.step[j] < tr.first_clamp) rel_all += rel2, learned_all += learned2, ++n_before_clamp;
        wcsv.row({wf.key, label, tr.step[j], double(tr.step[j]) * mc.dt, tr.E_err_max[j], tr.E_err_mean[j],
                  std::sqrt(rel2), std::sqrt(learned2), std::sqrt(abs2), tr.r_max[j]});
      }
      for (size_t j = 0; j < tr.step.size(); ++j)
        if (std::isfinite(tr.E_err_max[j])) ws.E_err_max = std::max(ws.E_err_max, tr.E_err_max[j]);
      ws.E_err_final = tr.E_err_max.back();
      ws.mismatch_rel = std::sqrt(rel_all / double(std::max<size_t>(n_before_clamp, 1)));
      ws.mismatch_rel_learned = std::sqrt(learned_all / double(std::max<size_t>(n_before_clamp, 1)));
      // Dense window: powers g p . (grad Phi - force) and g p . u at every step, integrated by the
      // trapezoid rule, against the observed change of E (batch means; finite states only).
      size_t n_dense = 0;
      // The window ends before the first clamp: past it the projection, not the dynamics, changes E.
      while (n_dense < tr.dz.size() && (tr.first_clamp < 0 || long(n_dense) < tr.first_clamp) &&
             tr.dz[n_dense].allFinite() && tr.dp[n_dense].allFinite() && tr.dE[n_dense].allFinite())
        ++n_dense;
      Mat<double> dG, dA;
      gradients(wf, stack(std::vector<Mat<double>>(tr.dz.begin(), tr.dz.begin() + long(n_dense)), mc.latent_dim), dG, dA);
      double work_m = 0, work_c = 0, prev_m = 0, prev_c = 0;
      for (size_t j = 0; j < n_dense; ++j) {
        double pm = 0, pc = 0, dE = 0;
        for (Index b = 0; b < B; ++b) {
          const Index r = Index(j) * B + b;
          const double g = g_inv(tr.dz[j].row(b).squaredNorm());
          pm += g * tr.dp[j].row(b).dot(dG.row(r) - tr.dforce[j].row(b)) / double(B);
          pc += g * tr.dp[j].row(b).dot(tr.dcontrol[j].row(b)) / double(B);
          dE += (tr.dE[j](b) - tr.E0(b)) / double(B);
        }
        if (j > 0) work_m += 0.5 * mc.dt * (pm + prev_m), work_c += 0.5 * mc.dt * (pc + prev_c);
        prev_m = pm, prev_c = pc;
        pcsv.row({wf.key, label, Index(j), double(j) * mc.dt, dE, work_m, work_c, work_m + work_c, pm, pc});
        ws.dense_change = dE, ws.dense_mismatch = work_m, ws.dense_control = work_c;
      }
      ws.dense_residual = ws.dense_change - ws.dense_mismatch - ws.dense_control;
      wms[{items[i].field, label}] = ws;
      progress.advance();
    }
    wcsv.close();
    pcsv.close();

    // Summary.
    Summary sum;
    auto growth_of = [&](const std::string& field, const std::string& config) {
      return by_key.at({0, field, config, cfg.h})->growth;
    };
    auto env_of = [&](const std::string& field, const std::string& config) {
      return by_key.at({0, field, config, cfg.h})->envelope_final;
    };
    // The standard error of the largest growth exponent of a configuration (the se of the field
    // that attains it).
    auto worst_growth_se = [&](const std::string& config) {
      double m = -1e300, se = std::nan("");
      for (const FieldCase& fc : cfg.fields) {
        const auto it = by_key.find({0, fc.key, config, cfg.h});
        if (it != by_key.end() && it->second->growth > m) m = it->second->growth, se = it->second->growth_se;
      }
      return se;
    };
    // The largest envelope and growth exponent of a configuration over the analytic fields.
    auto worst = [&](const std::string& config, bool growth) {
      double m = -1e300;
      for (const FieldCase& fc : cfg.fields) {
        const auto it = by_key.find({0, fc.key, config, cfg.h});
        if (it != by_key.end()) m = std::max(m, growth ? it->second->growth : it->second->envelope_final);
      }
      return m;
    };
    sum.add("steps", cfg.steps, "steps per analytic run");
    sum.add("h", cfg.h, "step size of the main sweep");
    sum.add("t_end", double(cfg.steps) * cfg.h, "final time of the main sweep");
    for (const Variant& v : vars) {
      if (v.curl_only) continue;
      std::string key = v.label();
      for (char& c : key) c = std::isalnum(static_cast<unsigned char>(c)) ? char(std::tolower(c)) : '_';
      while (!key.empty() && key.back() == '_') key.pop_back();
      std::string k2;
      for (char c : key)
        if (!(c == '_' && !k2.empty() && k2.back() == '_')) k2 += c;
      sum.add(k2 + "_envelope", worst(v.label(), false),
              v.label() + ": largest final |H - H0| envelope over the analytic fields", 2);
      sum.add(k2 + "_growth", worst(v.label(), true),
              v.label() + ": largest growth exponent of the envelope in t over the analytic fields", 2);
      sum.add(k2 + "_growth_se", worst_growth_se(v.label()), "standard error of " + k2 + "_growth", 2);
    }
    sum.add("batch", cfg.batch, "initial conditions per analytic run");
    sum.add("dim", cfg.dim, "dimension of the analytic fields");
    sum.add("fit_decades", cfg.fit_decades, "the growth exponent is fitted over this many final decades of t", 2);
    sum.add("h_scan_min", *std::min_element(cfg.h_scan.begin(), cfg.h_scan.end()), "smallest h of the h-scan", 3);
    sum.add("h_scan_max", *std::max_element(cfg.h_scan.begin(), cfg.h_scan.end()), "largest h of the h-scan", 3);
    sum.add("wm_batch", cfg.wm_batch, "initial conditions of the world-model runs");
    sum.add("models", nmod, "world models the study ran on");
    for (size_t k = 0; k < nmod; ++k) {
      const ModelConfig& mc = wmodels[k].config();
      ModelSummary ms(sum, models[k]);
      ms.add("wm_h", mc.dt, "step of the world-model runs (the model's dt)", 3);
      ms.add("wm_t_end", double(cfg.wm_steps) * mc.dt, "final time of the world-model runs", 3);
      ms.add("wm_alpha", mc.alpha_potential, "the model's alpha_potential (analytic drive strength)", 3);
    }
    // The rotation variants, on the curl fields only.
    for (const auto& [rot, key] : {std::pair<std::string, std::string>{"BAOAB[rot=naive]", "baoab_naive"},
                                   {"BAOAB[rot=boris-reference]", "baoab_boris_reference"}}) {
      sum.add(key + "_envelope", worst(rot, false), rot + ": largest final envelope over the curl fields", 2);
      sum.add(key + "_growth", worst(rot, true), rot + ": largest growth exponent over the curl fields", 2);
    }
    sum.add("baoab_harmonic_envelope", env_of("harmonic", "BAOAB"), "BAOAB: final envelope on the harmonic field", 2);
    sum.add("seed_harmonic_growth", growth_of("harmonic", "seed"), "seed: growth exponent on the harmonic field", 2);
    sum.add("baoab_h_slope", h_slope.at("BAOAB"), "BAOAB: slope of log envelope against log h (" + cfg.h_scan_field + ")", 2);
    sum.add("baoab_h_slope_se", h_slope_se.at("BAOAB"), "standard error of baoab_h_slope", 2);
    sum.add("aboba_h_slope", h_slope.at("ABOBA"), "ABOBA: slope of log envelope against log h", 2);
    sum.add("seed_h_slope", h_slope.at("seed"), "seed: slope of log envelope against log h", 2);
    {
      const Variant se{"seed", [] { SchemeVariants v = find_preset("seed")->variants; v.factors = MetricFactors::Exact; return v; }()};
      sum.add("seed_exact_h_slope", h_slope.at(se.label()), "seed with exact factors: slope of log envelope against log h", 2);
    }
    double seed15 = 0;
    for (size_t i = 0; i < items.size(); ++i)
      if (items[i].part == 0 && vars[items[i].var].label() == "seed" && cfg.fields[items[i].field].key == "harmonic")
        for (double e : traces[i].err15_max) seed15 = std::max(seed15, e);
    sum.add("seed_harmonic_force15_error_max", seed15,
            "seed: largest |H_1.5 - H_1.5(0)| on the harmonic field (H_1.5 = 1.5 Phi + kinetic)", 2);
    for (const auto& [key, ws] : wms) {
      const auto& [f, label] = key;
      const WmField& wf = wm_fields[f];
      const ModelConfig& mc = wmodels[wf.model].config();
      ModelSummary msum(sum, models[wf.model]);  // the default model keeps its keys
      const std::string k = wf.prefix + (label == "seed" ? "_seed" : "_baoab");
      const std::string what = label + " on " + wf.key + ": ";
      msum.add(k + "_energy_error_final", ws.E_err_final, what + "|E - E0| at the end (max over the batch)", 2);
      msum.add(k + "_energy_error_max", ws.E_err_max, what + "largest finite |E - E0| along the run", 2);
      msum.add(k + "_energy_error_max_before_clamp", ws.E_err_max_before_clamp,
               what + "largest finite |E - E0| at the recorded steps before that sample's first clamp", 2);
      msum.add(k + "_clamp_fraction", ws.clamp_fraction, what + "fraction of the sample-steps at the projection radius", 2);
      msum.add(k + "_mismatch_rel", ws.mismatch_rel, what + "rms of |force - grad Phi_eff| / |force| before the first clamp", 2);
      msum.add(k + "_mismatch_rel_learned", ws.mismatch_rel_learned,
              what + "rms of |force - grad Phi_eff| / |force - analytic drive| before the first clamp", 2);
      msum.add(k + "_dense_change", ws.dense_change, what + "mean change of E over the dense window", 2);
      msum.add(k + "_dense_mismatch_work", ws.dense_mismatch, what + "work of the force/gradient mismatch over the window", 2);
      msum.add(k + "_dense_control_work", ws.dense_control, what + "work of the control over the window", 2);
      msum.add(k + "_dense_residual", ws.dense_residual, what + "change of E not accounted for by the two works", 2);
      msum.add(k + "_clamp_events", ws.clamp_events, what + "sample-steps at the projection radius 0.99");
      msum.add(k + "_first_clamp_t", ws.first_clamp < 0 ? std::nan("") : double(ws.first_clamp) * mc.dt,
              what + "time of the first sample at the projection radius (NaN: never)", 3);
      msum.add(k + "_first_nonfinite_t", ws.first_nonfinite < 0 ? std::nan("") : double(ws.first_nonfinite) * mc.dt,
              what + "time of the first non-finite energy (NaN: never)", 3);
    }
    sum.add("wm_steps", cfg.wm_steps, "steps per world-model run");
    sum.add("wm_dense_steps", cfg.wm_dense, "steps of the dense power-balance window");
    sum.write(out, header);
    // The paper's side-by-side table of the world models (gamma = 0, T_c = 0, own dt).
    write_models_table(out.path("table_models.csv"), header, sum, models,
                       {{"mismatch |f - grad Phi| / |f|", "wm_baoab_mismatch_rel"},
                        {"BAOAB max |E - E0|", "wm_baoab_energy_error_max"},
                        {"seed max |E - E0|", "wm_seed_energy_error_max"},
                        {"design sign: BAOAB max |E - E0|", "wm_flip_baoab_energy_error_max"},
                        {"design sign: first clamp t", "wm_flip_baoab_first_clamp_t"}},
                       2);
    // The two causes of E's change separated (BAOAB): the force/potential mismatch (direct against
    // exact force), the control's work (exact with and without control) and the clamp (all
    // sample-steps against those before each sample's first clamp).
    write_models_table(out.path("table_exact_models.csv"), header, sum, models,
                       {{"at clamp", "wm_baoab_clamp_fraction"},
                        {"direct max |E - E0|", "wm_baoab_energy_error_max"},
                        {"direct before clamp", "wm_baoab_energy_error_max_before_clamp"},
                        {"exact max |E - E0|", "wm_exact_baoab_energy_error_max"},
                        {"exact before clamp", "wm_exact_baoab_energy_error_max_before_clamp"},
                        {"exact no control: at clamp", "wm_exact_free_baoab_clamp_fraction"},
                        {"exact no control: max |E - E0|", "wm_exact_free_baoab_energy_error_max"},
                        {"exact no control: before clamp", "wm_exact_free_baoab_energy_error_max_before_clamp"},
                        {"same with design sign: max |E - E0|", "wm_exact_free_flip_baoab_energy_error_max"}},
                       2);

    // Figures.
    const fs::path e_csv = out.path("energy.csv");
    // Per field, the presets and (separately, so that no two curves share a colour) the variants
    // around BAOAB and seed.
    for (size_t f = 0; f < nf; ++f) {
      Figure fig = energy_figure("energy error envelope (running max), presets, " + fields[f]->name() + ", h = " +
                                 format_double(cfg.h));
      Figure var = energy_figure("energy error envelope (running max), variants, " + fields[f]->name() + ", h = " +
                                 format_double(cfg.h));
      for (size_t v = 0; v < vars.size(); ++v) {
        if (vars[v].curl_only && !fields[f]->has_curl()) continue;
        const Series sr{e_csv, "t", "envelope", {{"part", "main"}, {"field", cfg.fields[f].key}, {"config", vars[v].label()}},
                        "", vars[v].label(), Style::lines};
        if (v < scheme_presets().size()) fig.series.push_back(sr);
        if (v >= scheme_presets().size() || vars[v].label() == "BAOAB" || vars[v].label() == "seed") var.series.push_back(sr);
      }
      render(fig, out.path("envelope_" + cfg.fields[f].key));
      render(var, out.path("variants_" + cfg.fields[f].key));
    }
    {
      Figure fig = energy_figure("energy error max_b |H(t) - H(0)| (not the envelope), " + fields[0]->name());
      for (const std::string c : {"seed", "BAOAB", "ABOBA", "BAOAB-strang"})
        fig.series.push_back({e_csv, "t", "error_max", {{"part", "main"}, {"field", cfg.fields[0].key}, {"config", c}}, "", c,
                              Style::lines});
      render(fig, out.path("energy_error"));
    }
    {
      Figure fig;
      fig.title = "final energy error envelope against h, " + fields[scan_field]->name() + ", " +
                  std::to_string(cfg.steps) + " steps";
      fig.x = {"step size h", "time units", true, {}, {}};
      fig.y = {"max over the run of max_b |H - H0|", "energy units", true, {}, {}};
      const fs::path g_csv = out.path("growth.csv");
      for (size_t v = 0; v < n_presets; ++v)
        fig.series.push_back({g_csv, "h", "envelope_final", {{"part", "h_scan"}, {"config", vars[v].label()}}, "",
                              vars[v].label(), Style::linespoints});
      const double e0 = by_key.at({1, cfg.h_scan_field, "BAOAB", cfg.h_scan.front()})->envelope_final;
      fig.slopes.push_back({2, cfg.h_scan.front(), e0 > 0 ? e0 : 1.0, "slope 2"});
      fig.key = "bottom right";
      render(fig, out.path("h_scaling"));
    }
    for (size_t k = 0; k < nmod; ++k) {  // the exact-force runs beside the direct ones, BAOAB
      Figure fig = energy_figure("world model " + models[k].name +
                                 ", BAOAB (gamma = 0, T_c = 0): |E - E0| with the direct and the exact force");
      fig.y.label = "|E - E0| (max over batch)";
      for (const WmField& wf : wm_fields)
        if (wf.model == k)
          fig.series.push_back({out.path("world_model.csv"), "t", "energy_error_max", {{"field", wf.key}, {"config", "BAOAB"}},
                                "", wf.base, Style::lines});
      render(fig, out.path(model_name_of(models[k], "energy_exact")));
    }
    for (const WmField& wf : wm_fields) {
      if (wf.exact) continue;  // in energy_exact
      const fs::path w_csv = out.path("world_model.csv");
      Figure fig;
      fig.title = wf.key + " (gamma = 0, T_c = 0): monitored energy error and force/gradient mismatch";
      fig.x = {"time t", "time units", true, {}, {}};
      fig.y = {"|E - E0| (max over batch);  |force - grad Phi| / |force| (rms)", "dimensionless", true, {}, {}};
      for (const auto& v : wm_vars) {
        fig.series.push_back({w_csv, "t", "energy_error_max", {{"field", wf.key}, {"config", v.label()}}, "",
                              v.label() + ": |E - E0|", Style::lines});
        fig.series.push_back({w_csv, "t", "mismatch_rel_rms", {{"field", wf.key}, {"config", v.label()}}, "",
                              v.label() + ": relative mismatch", Style::points});
      }
      render(fig, out.path("energy_" + wf.key));

      const fs::path p_csv = out.path("world_model_power.csv");
      Figure pw;
      pw.x = {"time t", "time units", false, {}, {}};
      pw.y = {"energy change", "energy units", false, {}, {}};
      // BAOAB only: its own integration error is small enough for the balance to be read; the
      // seed step's is not (its residual is in the summary).
      const std::vector<std::pair<std::string, std::string>> w = {{"field", wf.key}, {"config", "BAOAB"}};
      pw.title = wf.key + ", BAOAB: change of E against the work of the mismatch and of the control (batch mean)";
      pw.series.push_back({p_csv, "t", "energy_change", w, "", "E(t) - E(0)", Style::lines});
      pw.series.push_back({p_csv, "t", "predicted_change", w, "", "mismatch work + control work", Style::lines});
      pw.series.push_back({p_csv, "t", "control_work", w, "", "control work", Style::lines});
      pw.series.push_back({p_csv, "t", "mismatch_work", w, "", "mismatch work", Style::lines});
      pw.key = "top left";
      render(pw, out.path("power_" + wf.key));
    }
    for (const auto& name : out.commit()) std::cout << (opt.out_dir / name).string() << '\n';
  });
}
