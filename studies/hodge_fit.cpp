// hodge_fit: a real Helmholtz-Hodge decomposition of the force fields (integrators/fits/), the
// conservativity defect of the potential net, and parameter identification from trajectories.
//
// 1. Validation on analytic fields in D = 3 with known decompositions: an exact-in-basis sum
//    (harmonic + two rotation fields), non-polynomial fields (the hyperbolic drive, a vortex,
//    their sum), a harmonic field (uniform force) and a double well (Dirichlet and free
//    potential), fitted at degrees 0..p_max; held-out fractions against the known ones.
// 2. Every listed world model (results/model/models.json, --models; D = 16): force head, kick
//    (force - control) and learned part (force - alpha dU) at uniform chart weights and zero
//    action, for a ladder of bases; the conservativity defect |force - grad Phi_eff| / |force| for
//    uniform and one-hot chart weights, of the direct force heads and of the exact conservative
//    force (exact_force_terms, REFERENCE-v2.md 3: reverse mode, against the forward-mode Jet
//    gradient, so its defect is rounding); the reference's own Hodge diagnostic on rollouts of the
//    same model, for comparison. Rows carry a `model` column; the default model keeps the summary
//    keys it had alone, every other model's keys end in its name (common/model_outputs.hpp).
// 3. Identification of gamma, alpha, beta_curl and the kick weight from seed-scheme trajectories
//    with observation noise sigma, several noise draws each; and a misspecified model (BAOAB on
//    seed data).
// Wall-clock times are printed, never written: the files must not depend on the machine; the
// CSVs report the fit's cost as Jacobian size and sparsity and iteration counts.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>

#include "common/csv.hpp"
#include "common/distributed_for.hpp"
#include "common/fits_codec.hpp"
#include "common/hodge_verdict.hpp"
#include "common/model_outputs.hpp"
#include "common/figure.hpp"
#include "common/fit.hpp"
#include "common/output_dir.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "common/provenance.hpp"
#include "common/rank_session.hpp"
#include "common/study_cli.hpp"
#include "common/summary.hpp"
#include "integrators/fields/field_spec.hpp"
#include "integrators/fits/ball_sampling.hpp"
#include "integrators/fits/hodge_target.hpp"
#include "integrators/fits/identification.hpp"
#include "integrators/fits/test_fields.hpp"
#include "model/rollout.hpp"

namespace {

using namespace cwm;
using namespace cwm::fits;
using namespace cwm::study;
namespace fs = std::filesystem;

const double kNaN = std::numeric_limits<double>::quiet_NaN();

double rms(const Mat<double>& m) { return std::sqrt(m.squaredNorm() / double(m.rows())); }

Mat<double> force_of(const std::string& spec, const Mat<double>& z) {
  if (spec.empty()) return Mat<double>::Zero(z.rows(), z.cols());
  FieldValues<double> v;
  fields::make_field<double>(spec, int(z.cols()))->evaluate(z, v);
  return v.force;
}

// ---- 1. analytic fields ---------------------------------------------------------------------

struct AnalyticCase {
  std::string key, field;
  PotentialBoundary boundary;
  // Known fractions: from the named conservative / solenoidal parts at the points ("" = none),
  // or the L^2 limit given directly (harmonic fields), or unknown.
  enum class Known { Parts, Limit, Unknown } known;
  std::string cons, sol;
  HodgeFractions limit;
};

std::vector<AnalyticCase> analytic_cases() {
  using K = AnalyticCase::Known;
  const auto D = PotentialBoundary::Dirichlet, F = PotentialBoundary::Free;
  HodgeFractions harmonic_limit;
  harmonic_limit.residual = 1;
  HodgeFractions gradient_limit;
  gradient_limit.conservative = 1;
  return {
      {"exact", "harmonic:omega=1.5+rotation-force:s=2+rotation-force:s=0.7,i=1,j=2", D, K::Parts,
       "harmonic:omega=1.5", "rotation-force:s=2+rotation-force:s=0.7,i=1,j=2", {}},
      {"drive", "hyperbolic-drive:alpha=0.5", D, K::Parts, "hyperbolic-drive:alpha=0.5", "", {}},
      {"vortex", "vortex-force:s=1", D, K::Parts, "", "vortex-force:s=1", {}},
      {"mixed", "hyperbolic-drive:alpha=0.5+vortex-force:s=1", D, K::Parts, "hyperbolic-drive:alpha=0.5",
       "vortex-force:s=1", {}},
      {"uniform", "uniform-force:c=1,k=0", D, K::Limit, "", "", harmonic_limit},
      {"doublewell_dirichlet", "double-well:a=1,b=0.5", D, K::Unknown, "", "", {}},
      {"doublewell_free", "double-well:a=1,b=0.5", F, K::Limit, "", "", gradient_limit},
  };
}

struct AnalyticItem {
  size_t c;
  int degree;
};

struct FitRow {
  HodgeFitResult fit;
  HodgeFractions known;  // NaN when unknown
  double seconds = 0;
  CWM_CODEC_FIELDS(fit, known, seconds)
};
CWM_CODEC_BLANK(FitRow, FitRow{codec::blank<HodgeFitResult>(), {}, 0.0})

HodgeFractions unknown_fractions() {
  HodgeFractions f;
  f.conservative = f.solenoidal = f.residual = kNaN;
  return f;
}

FitRow run_analytic(const AnalyticCase& ac, int degree, Index samples, std::uint64_t seed) {
  HodgeFitOptions o;
  o.phi_degree = o.curl_degree = degree;
  o.boundary = ac.boundary;
  o.samples = samples;
  o.seed = seed;
  const int D = 3;
  const auto field = fields::make_field<double>(ac.field, D);
  const auto t0 = std::chrono::steady_clock::now();
  FitRow row{fit_hodge(field_part(*field, FieldPart::Force), D, o), unknown_fractions()};
  row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (ac.known == AnalyticCase::Known::Limit) row.known = ac.limit;
  if (ac.known == AnalyticCase::Known::Parts) {
    const Mat<double> zh = sample_ball(samples, D, o.radius, seed, 1);  // the held-out points
    const double nf = rms(force_of(ac.field, zh));
    row.known.conservative = rms(force_of(ac.cons, zh)) / nf;
    row.known.solenoidal = rms(force_of(ac.sol, zh)) / nf;
    row.known.residual = 0;
  }
  return row;
}

// ---- 2. the model -----------------------------------------------------------------------------

struct ModelItem {
  size_t model;  // index into the run's models
  std::string part;
  int p, q;
};

// The reference's Hodge diagnostic (REFERENCE.md 4 step 2) on rollouts of the model: its
// harmonic ratio, identically zero up to rounding (7.3).
struct ReferenceDiagnostic {  // plain numbers: the codec sends its bytes
  double harmonic_mean = 0, harmonic_max = 0, conservative_mean = 0, solenoidal_mean = 0;
};

ReferenceDiagnostic reference_diagnostic(const WorldModel<double>& m, Index B, Index H, std::uint64_t seed) {
  const ModelConfig& c = m.config();
  const Mat<double> z0 = sample_ball(B, c.latent_dim, 0.9, seed, 2);
  const Mat<double> actions = Mat<double>::Zero(B, H * c.action_width());
  const Mat<double> rw0 = chart_weights_row(c.num_charts, -1).replicate(B, 1);
  PhiloxNoise<double> noise(seed);
  const RolloutOutput<double> o = rollout(m, z0, actions, rw0, noise);
  ReferenceDiagnostic d;
  d.harmonic_mean = o.hodge_harmonic_ratio.mean();
  d.harmonic_max = o.hodge_harmonic_ratio.maxCoeff();
  d.conservative_mean = o.hodge_conservative_ratio.mean();
  d.solenoidal_mean = o.hodge_solenoidal_ratio.mean();
  return d;
}

// ---- 3. identification ----------------------------------------------------------------------

struct IdentItem {
  std::string model_scheme;
  double sigma;
  int replica;
};

PhysicalParams ident_truth() {
  PhysicalParams p;
  p[ParamId::Gamma] = 0.8;
  p[ParamId::Alpha] = 0.35;
  p[ParamId::BetaCurl] = 1.3;
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  const RankSession ranks(argc, argv);
  std::string model_names;
  Index samples = 2000, model_samples = model_fit_samples(false);
  int max_degree = 6, replicas = 8;
  const StudyOptions opt = parse_cli(
      argc, argv, "hodge_fit",
      "Helmholtz-Hodge least-squares fits of analytic and learned force fields, the conservativity defect of "
      "the potential net, and parameter identification from trajectories.",
      [&](CLI::App& app) {
        add_models_option(app, model_names);
        app.add_option("--samples", samples, "fit points per analytic fit")->check(CLI::Range(50, 1000000));
        app.add_option("--model-samples", model_samples, "fit points per model fit")->check(CLI::Range(50, 1000000));
        app.add_option("--max-degree", max_degree, "largest analytic degree")->check(CLI::Range(1, 12));
        app.add_option("--replicas", replicas, "noise draws per identification noise level")->check(CLI::Range(1, 1000));
      });
  return guarded(opt.study, [&] {
    if (opt.quick) samples = std::min<Index>(samples, 400), model_samples = std::min<Index>(model_samples, model_fit_samples(true)),
                   max_degree = std::min(max_degree, 3), replicas = std::min(replicas, 2);
    register_test_fields<double>();
    const auto cases = analytic_cases();
    std::vector<AnalyticItem> aitems;
    for (size_t c = 0; c < cases.size(); ++c)
      for (int p = 0; p <= max_degree; ++p) aitems.push_back({c, p});

    const std::vector<StudyModel> models = select_models(model_names);
    const size_t nm = models.size();
    std::vector<std::vector<HodgeTarget>> targets(nm);  // [model][part]
    for (size_t k = 0; k < nm; ++k)
      for (const std::string part : {"force", "kick", "learned"}) {
        HodgeTargetSpec ts;
        ts.field = "world-model";
        ts.weights = models[k].weights.string();
        ts.part = part;
        targets[k].push_back(make_hodge_target(ts));
      }
    auto config_of = [&](size_t k) -> const ModelConfig& { return targets[k].front().model->config(); };
    std::vector<ModelItem> mitems;
    for (size_t k = 0; k < nm; ++k)
      for (const HodgeTarget& t : targets[k])
        for (auto [p, q] : model_fit_bases(opt.quick)) mitems.push_back({k, t.spec.part, p, q});

    std::vector<IdentItem> iitems;
    const std::vector<double> sigmas = opt.quick ? std::vector<double>{0, 1e-3}
                                                 : std::vector<double>{0, 1e-5, 1e-4, 1e-3, 1e-2};
    for (double s : sigmas)
      for (int r = 0; r < (s == 0 ? 1 : replicas); ++r) iitems.push_back({"seed", s, r});
    iitems.push_back({"BAOAB", 0.0, 0});  // misspecified model on the same data

    // The defect at the held-out points of the model fits, for uniform and one-hot charts, direct
    // and exact force: items (model, chart weights, exact), model-major (every model sees the same
    // points and seeds).
    struct DefectItem {
      size_t model, chart;
      bool exact;
    };
    std::vector<DefectItem> ditems;
    for (size_t k = 0; k < nm; ++k)
      for (size_t c = 0; c <= size_t(config_of(k).num_charts); ++c)
        for (const bool exact : {false, true}) ditems.push_back({k, c, exact});

    // Every sweep runs over the ranks (and threads), its results gathered in item order.
    Progress bar("hodge_fit", aitems.size() + mitems.size() + ditems.size() + nm + iitems.size());
    // 1. analytic
    std::vector<std::optional<FitRow>> arows_opt(aitems.size());
    distributed_for(
        aitems.size(), opt.threads,
        [&](size_t i) {
          arows_opt[i] = run_analytic(cases[aitems[i].c], aitems[i].degree, samples, derive_seed(opt.seed, 1));
          bar.advance();
        },
        [&](size_t i) { return std::tie(arows_opt[i]); });
    // 2. model fits (one Ceres thread each; the items run in parallel)
    std::vector<std::optional<FitRow>> mrows_opt(mitems.size());
    distributed_for(
        mitems.size(), opt.threads,
        [&](size_t i) {
          const HodgeTarget* t = nullptr;
          for (const HodgeTarget& x : targets[mitems[i].model])
            if (x.spec.part == mitems[i].part) t = &x;
          const HodgeFitOptions o = model_fit_options(mitems[i].p, mitems[i].q, model_samples, derive_seed(opt.seed, 2));
          const auto t0 = std::chrono::steady_clock::now();
          mrows_opt[i].emplace(FitRow{fit_hodge(t->f, t->dim, o), unknown_fractions()});
          mrows_opt[i]->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          bar.advance();
        },
        [&](size_t i) { return std::tie(mrows_opt[i]); });
    std::vector<FitRow> arows, mrows;
    for (auto& r : arows_opt) arows.push_back(std::move(*r));
    for (auto& r : mrows_opt) mrows.push_back(std::move(*r));
    std::vector<Mat<double>> zd(nm);  // the held-out points of model k's fits
    for (size_t k = 0; k < nm; ++k) {
      const HodgeFitOptions o = model_fit_options(0, 0, model_samples, derive_seed(opt.seed, 2));
      zd[k] = sample_ball(model_samples, config_of(k).latent_dim, o.radius, o.seed, 1);
    }
    std::vector<ConservativityDefect> dvalues(ditems.size());
    distributed_for(
        ditems.size(), opt.threads,
        [&](size_t i) {
          const DefectItem& d = ditems[i];
          dvalues[i] = conservativity_defect(*targets[d.model].front().model, zd[d.model],
                                             chart_weights_row(config_of(d.model).num_charts, int(d.chart) - 1), d.exact);
          bar.advance();
        },
        [&](size_t i) { return std::tie(dvalues[i]); });
    std::vector<std::vector<ConservativityDefect>> defects(nm);  // [model][uniform, chart 0, ...]
    std::vector<std::vector<ConservativityDefect>> exact_defects(nm);  // the same with the exact force
    for (size_t i = 0; i < ditems.size(); ++i) (ditems[i].exact ? exact_defects : defects)[ditems[i].model].push_back(dvalues[i]);
    // The reference's diagnostic on rollouts, per model.
    std::vector<ReferenceDiagnostic> refs(nm);
    distributed_for(
        nm, opt.threads,
        [&](size_t k) {
          refs[k] = reference_diagnostic(*targets[k].front().model, opt.quick ? 8 : 32, opt.quick ? 4 : 16,
                                         derive_seed(opt.seed, 3));
          bar.advance();
        },
        [&](size_t k) { return std::tie(refs[k]); });
    // 3. identification
    const Trajectories clean = simulate_trajectories(TrajectorySetup{}, ident_truth(), 0.0);
    std::vector<IdentifyResult> irows(iitems.size());
    distributed_for(
        iitems.size(), opt.threads,
        [&](size_t i) {
          const Trajectories data = with_noise(clean, iitems[i].sigma, derive_seed(opt.seed, 100 + i));
          IdentifyOptions o;
          o.scheme = iitems[i].model_scheme;
          o.fit = {ParamId::Gamma, ParamId::Alpha, ParamId::BetaCurl, ParamId::KickWeight};
          irows[i] = identify(data, o);
          bar.advance();
        },
        [&](size_t i) { return std::tie(irows[i]); });

    // ---- files ----
    OutputDir out(opt.out_dir);
    const CsvHeader header = make_header(
        opt, {{"samples", samples},
              {"model_samples", model_samples},
              {"max_degree", max_degree},
              {"replicas", replicas},
              {"radius", HodgeFitOptions{}.radius},
              {"ridge", HodgeFitOptions{}.ridge},
              {"models", models_config(models)},
              {"identification", {{"scheme", "seed"}, {"field", TrajectorySetup{}.field}, {"steps", TrajectorySetup{}.steps},
                                  {"particles", TrajectorySetup{}.particles}, {"dt", TrajectorySetup{}.dt}}}});
    const std::vector<std::string> fit_cols = {"phi_degree", "curl_degree", "phi_terms", "curl_terms", "parameters",
                                               "residual_rows", "jacobian_nnz_per_row", "linear_solver", "iterations",
                                               "fit_conservative", "fit_solenoidal", "fit_residual",
                                               "holdout_conservative", "holdout_solenoidal", "holdout_residual"};
    auto fit_cells = [](const HodgeFitResult& r) -> std::vector<Cell> {
      return {r.basis.phi_degree(), r.basis.curl_degree(), r.basis.phi_size(), r.basis.curl_size(), r.parameters,
              r.residuals, r.nonzeros_per_row, r.linear_solver, r.iterations, r.fit.conservative, r.fit.solenoidal,
              r.fit.residual, r.holdout.conservative, r.holdout.solenoidal, r.holdout.residual};
    };
    {
      std::vector<std::string> cols = {"case", "field", "boundary", "degree"};
      cols.insert(cols.end(), fit_cols.begin(), fit_cols.end());
      for (const char* c : {"known_conservative", "known_solenoidal", "known_residual", "error_conservative",
                            "error_solenoidal", "error_residual"})
        cols.push_back(c);
      CsvWriter csv(out.path("analytic.csv"), header, cols);
      for (size_t i = 0; i < aitems.size(); ++i) {
        const AnalyticCase& ac = cases[aitems[i].c];
        const FitRow& r = arows[i];
        std::vector<Cell> row = {ac.key, ac.field, boundary_name(ac.boundary), aitems[i].degree};
        for (Cell& c : fit_cells(r.fit)) row.push_back(std::move(c));
        const HodgeFractions& k = r.known;
        row.insert(row.end(), {k.conservative, k.solenoidal, k.residual,
                               std::abs(r.fit.holdout.conservative - k.conservative),
                               std::abs(r.fit.holdout.solenoidal - k.solenoidal),
                               std::abs(r.fit.holdout.residual - k.residual)});
        csv.row(row);
      }
      csv.close();
    }
    {
      std::vector<std::string> cols = {"model", "part"};
      cols.insert(cols.end(), fit_cols.begin(), fit_cols.end());
      CsvWriter csv(out.path("model.csv"), header, cols);
      CsvHeader th = header;
      th.extra.emplace_back("digits", "3");
      CsvWriter table(out.path("table_model.csv"), th,
                      {"model", "part", "phi degree", "curl degree", "coefficients", "conservative", "solenoidal", "residual"});
      for (size_t i = 0; i < mitems.size(); ++i) {
        const std::string& name = models[mitems[i].model].name;
        std::vector<Cell> row = {name, mitems[i].part};
        for (Cell& c : fit_cells(mrows[i].fit)) row.push_back(std::move(c));
        csv.row(row);
        const HodgeFitResult& r = mrows[i].fit;
        table.row({name, mitems[i].part, r.basis.phi_degree(), r.basis.curl_degree(), r.parameters, r.holdout.conservative,
                   r.holdout.solenoidal, r.holdout.residual});
      }
      csv.close();
      table.close();
    }
    {
      CsvHeader th = header;
      th.extra.emplace_back("digits", "3");
      CsvWriter csv(out.path("table_defect.csv"), th,
                    {"model", "force", "chart weights", "force rms", "learned rms", "mismatch rms", "defect",
                     "defect of learned part"});
      for (size_t m = 0; m < nm; ++m)
        for (const bool exact : {false, true})  // the exact force: uniform charts only (all charts: the summary)
          for (size_t k = 0; k < (exact ? 1 : defects[m].size()); ++k) {
            const ConservativityDefect& d = (exact ? exact_defects : defects)[m][k];
            csv.row({models[m].name, std::string(exact ? "exact" : "direct"),
                     k == 0 ? std::string("uniform") : "chart " + std::to_string(k - 1), d.force_rms, d.learned_rms,
                     d.mismatch_rms, d.defect, d.defect_learned});
          }
      csv.close();
    }
    {
      CsvWriter csv(out.path("identification.csv"), header,
                    {"model_scheme", "sigma", "replica", "param", "truth", "start", "estimate", "error", "std_error",
                     "rms_position_error", "identifiable", "iterations"});
      for (size_t i = 0; i < iitems.size(); ++i)
        for (ParamId id : kAllParams) {
          const IdentifyResult& r = irows[i];
          csv.row({iitems[i].model_scheme, iitems[i].sigma, iitems[i].replica, param_name(id), r.truth[id], r.start[id],
                   r.estimate[id], r.estimate[id] - r.truth[id], r.std_error[size_t(id)], r.rms_position_error,
                   r.identifiable, r.iterations});
        }
      csv.close();
    }
    // RMS error and mean standard error over the replicas, per noise level > 0 and parameter.
    struct NoiseRow {
      double sigma;
      ParamId id;
      double rms_error, mean_std_error;
    };
    std::vector<NoiseRow> noise_rows;
    for (double s : sigmas) {
      if (s == 0) continue;
      for (ParamId id : kAllParams) {
        double e2 = 0, se = 0;
        int n = 0;
        for (size_t i = 0; i < iitems.size(); ++i)
          if (iitems[i].model_scheme == "seed" && iitems[i].sigma == s) {
            const double e = irows[i].estimate[id] - irows[i].truth[id];
            e2 += e * e, se += irows[i].std_error[size_t(id)], ++n;
          }
        noise_rows.push_back({s, id, std::sqrt(e2 / n), se / n});
      }
    }
    {
      CsvWriter csv(out.path("identification_noise.csv"), header, {"sigma", "param", "rms_error", "mean_std_error"});
      for (const NoiseRow& r : noise_rows) csv.row({r.sigma, param_name(r.id), r.rms_error, r.mean_std_error});
      csv.close();
    }

    // ---- summary ----
    auto analytic_row = [&](const std::string& key, int degree) -> const FitRow& {
      for (size_t i = 0; i < aitems.size(); ++i)
        if (cases[aitems[i].c].key == key && aitems[i].degree == degree) return arows[i];
      throw std::logic_error("hodge_fit: missing analytic item " + key);
    };
    auto model_fit_of = [&](size_t m, const std::string& part, int p, int q) -> const HodgeFitResult& {
      for (size_t i = 0; i < mitems.size(); ++i)
        if (mitems[i].model == m && mitems[i].part == part && mitems[i].p == p && mitems[i].q == q) return mrows[i].fit;
      throw std::logic_error("hodge_fit: missing model item " + part);
    };
    double exact_err = 0;
    for (int p = 0; p <= max_degree; ++p) {
      const FitRow& r = analytic_row("exact", p);
      exact_err = std::max({exact_err, std::abs(r.fit.holdout.conservative - r.known.conservative),
                            std::abs(r.fit.holdout.solenoidal - r.known.solenoidal), r.fit.holdout.residual});
    }
    Summary s;
    s.add("max_degree", max_degree, "largest degree of the analytic fits", 2);
    s.add("samples", samples, "fit points (and held-out points) per analytic fit", 4);
    s.add("exact_max_error", exact_err, "max over degrees of |fitted - known| held-out fraction, exact-in-basis field", 2);
    const FitRow& drive = analytic_row("drive", max_degree);
    s.add("drive_residual", drive.fit.holdout.residual, "held-out residual fraction of the hyperbolic drive at max degree");
    s.add("drive_residual_degree_two", analytic_row("drive", std::min(2, max_degree)).fit.holdout.residual,
          "held-out residual fraction of the hyperbolic drive at degree 2");
    s.add("drive_conservative", drive.fit.holdout.conservative, "held-out conservative fraction of the drive at max degree");
    s.add("vortex_residual", analytic_row("vortex", max_degree).fit.holdout.residual,
          "held-out residual fraction of the vortex at max degree");
    s.add("vortex_residual_degree_two", analytic_row("vortex", std::min(2, max_degree)).fit.holdout.residual,
          "held-out residual fraction of the vortex at degree 2");
    const FitRow& mixed = analytic_row("mixed", max_degree);
    s.add("mixed_error", std::max(std::abs(mixed.fit.holdout.conservative - mixed.known.conservative),
                                  std::abs(mixed.fit.holdout.solenoidal - mixed.known.solenoidal)),
          "drive + vortex: max |fitted - known| of the two held-out fractions at max degree", 2);
    s.add("mixed_known_solenoidal", mixed.known.solenoidal, "drive + vortex: known solenoidal fraction");
    s.add("uniform_residual", analytic_row("uniform", max_degree).fit.holdout.residual,
          "uniform force (harmonic): held-out residual fraction at max degree");
    s.add("uniform_conservative", analytic_row("uniform", max_degree).fit.holdout.conservative,
          "uniform force: held-out conservative fraction at max degree (sampling leakage)");
    s.add("doublewell_dirichlet_residual", analytic_row("doublewell_dirichlet", max_degree).fit.holdout.residual,
          "double well, Dirichlet potential: held-out residual (its harmonic part) at max degree");
    s.add("doublewell_free_residual", analytic_row("doublewell_free", max_degree).fit.holdout.residual,
          "double well, free potential: held-out residual at max degree", 2);

    const auto [bp, bq] = model_fit_bases(opt.quick).back();
    const auto [sp, sq] = model_fit_bases(opt.quick).front();
    s.add("model_samples", model_samples, "fit points (and held-out points) per model fit", 4);
    s.add("model_phi_degree", bp, "potential degree of the largest model basis", 2);
    s.add("model_curl_degree", bq, "stream-function degree of the largest model basis", 2);
    s.add("models", nm, "world models fitted");
    // The paper's side-by-side table of the models (largest basis, uniform charts).
    CsvHeader mth = header;
    mth.extra.emplace_back("digits", "3");
    CsvWriter models_table(out.path("table_models.csv"), mth,
                           {"model", "learned share", "force: conservative", "force: solenoidal", "force: residual",
                            "learned: conservative", "defect", "exact-force defect", "reference harmonic max"});
    for (size_t m = 0; m < nm; ++m) {
      ModelSummary ms(s, models[m]);
      const std::vector<ConservativityDefect>& dm = defects[m];
      ms.add("model_dim", config_of(m).latent_dim, "latent dimension of the model", 2);
      for (const std::string part : {"force", "kick", "learned"}) {
        const HodgeFitResult& r = model_fit_of(m, part, bp, bq);
        ms.add("model_" + part + "_conservative", r.holdout.conservative, "model " + part + ": held-out conservative fraction, largest basis");
        ms.add("model_" + part + "_solenoidal", r.holdout.solenoidal, "model " + part + ": held-out solenoidal fraction, largest basis");
        ms.add("model_" + part + "_residual", r.holdout.residual, "model " + part + ": held-out residual fraction, largest basis");
        ms.add("model_" + part + "_fit_residual", r.fit.residual, "model " + part + ": in-sample residual fraction, largest basis");
        ms.add("model_" + part + "_residual_smallest", model_fit_of(m, part, sp, sq).holdout.residual,
               "model " + part + ": held-out residual fraction, smallest basis");
      }
      const HodgeFitResult& big = model_fit_of(m, "learned", bp, bq);
      ms.add("model_parameters", big.parameters, "coefficients of the largest model basis", 5);
      ms.add("model_residual_rows", big.residuals, "Jacobian rows of a model fit (samples x D)", 6);
      ms.add("model_nnz_per_row", big.nonzeros_per_row, "structural nonzeros per Jacobian row, largest model basis", 4);
      ms.add("model_iterations", big.iterations, "Levenberg-Marquardt iterations of the largest model fit", 2);
      ms.add("defect", dm[0].defect, "conservativity defect |force - grad Phi_eff| / |force|, uniform chart weights");
      ms.add("defect_learned", dm[0].defect_learned, "the same relative to the learned part force - alpha dU");
      double dmin = INFINITY, dmax = 0;
      for (size_t k = 1; k < dm.size(); ++k)
        dmin = std::min(dmin, dm[k].defect_learned), dmax = std::max(dmax, dm[k].defect_learned);
      ms.add("defect_learned_min_chart", dmin, "smallest learned-part defect over one-hot chart weights");
      ms.add("defect_learned_max_chart", dmax, "largest learned-part defect over one-hot chart weights");
      ms.add("learned_share", dm[0].learned_rms / dm[0].force_rms, "|force - alpha dU| / |force|, uniform charts");
      double exact_max = 0;
      for (const ConservativityDefect& d : exact_defects[m]) exact_max = std::max(exact_max, d.defect);
      ms.add("defect_exact", exact_defects[m][0].defect,
             "conservativity defect of the exact force (exact_force_terms) against the Jet gradient, uniform chart weights", 2);
      ms.add("defect_exact_learned", exact_defects[m][0].defect_learned,
             "the same relative to the exact force's learned part force - alpha dU", 2);
      ms.add("defect_exact_max_chart", exact_max, "largest exact-force defect over uniform and one-hot chart weights", 2);
      ms.add("exact_force_rms_ratio", exact_defects[m][0].force_rms / dm[0].force_rms,
             "|exact force| / |direct force|, uniform charts");
      ms.add("reference_harmonic_mean", refs[m].harmonic_mean, "the reference's harmonic ratio on rollouts: mean", 2);
      ms.add("reference_harmonic_max", refs[m].harmonic_max, "the reference's harmonic ratio on rollouts: max", 2);
      ms.add("reference_solenoidal_mean", refs[m].solenoidal_mean, "the reference's solenoidal ratio on rollouts: mean");
      const HodgeFitResult& force = model_fit_of(m, "force", bp, bq);
      models_table.row({models[m].name, dm[0].learned_rms / dm[0].force_rms, force.holdout.conservative,
                        force.holdout.solenoidal, force.holdout.residual, big.holdout.conservative, dm[0].defect,
                        exact_defects[m][0].defect, refs[m].harmonic_max});
    }
    models_table.close();

    double nf_err = 0, seed_kick = kNaN, mis_kick = kNaN, mis_gamma = kNaN;
    for (size_t i = 0; i < iitems.size(); ++i) {
      if (iitems[i].sigma != 0) continue;
      if (iitems[i].model_scheme == "seed") {
        for (ParamId id : kAllParams) nf_err = std::max(nf_err, std::abs(irows[i].estimate[id] - irows[i].truth[id]));
        seed_kick = irows[i].estimate[ParamId::KickWeight];
      } else {
        mis_kick = irows[i].estimate[ParamId::KickWeight];
        mis_gamma = irows[i].estimate[ParamId::Gamma];
      }
    }
    s.add("ident_noise_free_max_error", nf_err, "max |estimate - truth| over the four parameters, noise-free seed data", 2);
    s.add("ident_seed_kick_weight", seed_kick, "estimated kick weight per step, seed scheme, noise-free", 6);
    s.add("ident_misspecified_kick_weight", mis_kick, "kick weight estimated by a BAOAB model on seed data");
    s.add("ident_misspecified_gamma", mis_gamma, "gamma estimated by a BAOAB model on seed data (truth 0.8)");
    if (noise_rows.size() >= 2 * kNumParams) {
      std::vector<double> xs, ys;
      double calib = 0;
      for (const NoiseRow& r : noise_rows) xs.push_back(r.sigma), ys.push_back(r.rms_error), calib += r.rms_error / r.mean_std_error;
      s.add("ident_error_slope", log_log_fit(xs, ys).slope, "slope of log RMS parameter error against log sigma (all parameters)");
      s.add("ident_calibration", calib / double(noise_rows.size()),
            "mean ratio of RMS error to the mean reported standard error (1 = calibrated)");
      for (const NoiseRow& r : noise_rows)
        if (r.sigma == 1e-3) s.add("ident_" + param_name(r.id) + "_error_mid_noise", r.rms_error,
                                   "RMS error of " + param_name(r.id) + " at sigma = 1e-3");
    }
    s.write(out, header);

    // ---- figures ----
    const auto acsv = out.path("analytic.csv");
    Figure fc{"Hodge fit on analytic fields (D = 3): held-out residual fraction", {"degree p = q", "", false},
              {"residual fraction |h| / |f|", "", true}, {}, {}, "bottom left"};
    for (const auto& [key, title] : std::vector<std::pair<std::string, std::string>>{
             {"drive", "hyperbolic drive"}, {"vortex", "vortex"}, {"mixed", "drive + vortex"},
             {"uniform", "uniform (harmonic)"}, {"doublewell_dirichlet", "double well, Dirichlet"}})
      fc.series.push_back({acsv, "degree", "holdout_residual", {{"case", key}}, "", title});
    render(fc, out.path("convergence"));
    Figure fe{"Exact-in-basis and drive + vortex: error of the held-out fractions", {"degree p = q", "", false},
              {"|fitted - known|", "", true}, {}, {}, "top right"};
    fe.series.push_back({acsv, "degree", "error_conservative", {{"case", "exact"}}, "", "exact: conservative"});
    fe.series.push_back({acsv, "degree", "error_conservative", {{"case", "mixed"}}, "", "drive + vortex: conservative"});
    fe.series.push_back({acsv, "degree", "error_solenoidal", {{"case", "mixed"}}, "", "drive + vortex: solenoidal"});
    render(fe, out.path("known_fractions"));
    // One figure per model (six series each; overlaid, twelve would not be legible).
    const auto mcsv = out.path("model.csv");
    for (size_t m = 0; m < nm; ++m) {
      Figure fm{"Model " + models[m].name + " (D = " + std::to_string(config_of(m).latent_dim) +
                    "): held-out fractions against basis size",
                {"coefficients", "", true, 100.0, 40000.0}, {"fraction of |f|", "", false, 0.0, std::nullopt}, {}, {},
                "center right"};
      for (const auto& [part, label] : std::vector<std::pair<std::string, std::string>>{{"force", "force head"}, {"learned", "learned part"}}) {
        const std::vector<std::pair<std::string, std::string>> where = {model_row(models[m]), {"part", part}};
        fm.series.push_back({mcsv, "parameters", "holdout_conservative", where, "", label + ": conservative", Style::points});
        fm.series.push_back({mcsv, "parameters", "holdout_solenoidal", where, "", label + ": solenoidal", Style::points});
        fm.series.push_back({mcsv, "parameters", "holdout_residual", where, "", label + ": residual", Style::points});
      }
      render(fm, out.path(model_name_of(models[m], "model_fractions")));
    }
    if (!noise_rows.empty()) {
      const auto ncsv = out.path("identification_noise.csv");
      Figure fi{"Identification from seed-scheme trajectories: error against observation noise",
                {"noise s.d. sigma", "", true}, {"RMS parameter error", "", true}, {},
                {{1.0, noise_rows.front().sigma, noise_rows.front().rms_error, "slope 1"}}, "top left"};
      for (ParamId id : kAllParams) {
        fi.series.push_back({ncsv, "sigma", "rms_error", {{"param", param_name(id)}}, "", param_name(id)});
        fi.series.push_back({ncsv, "sigma", "mean_std_error", {{"param", param_name(id)}}, "", param_name(id) + " (std error)", Style::lines});
      }
      render(fi, out.path("identification_noise"));
    }
    out.commit();

    // Times go to the terminal only.
    double at = 0, mt = 0;
    for (const FitRow& r : arows) at += r.seconds;
    for (const FitRow& r : mrows) mt += r.seconds;
    std::cerr << "hodge_fit: analytic fits " << at << " s, model fits " << mt << " s (largest: "
              << mrows.back().seconds << " s for " << mrows.back().fit.parameters << " coefficients, "
              << mrows.back().fit.linear_solver << ")\n";
  });
}
