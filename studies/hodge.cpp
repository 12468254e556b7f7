// hodge: the reference's Hodge diagnostic on every listed world model (results/model/models.json,
// --models), and what a real Helmholtz-Hodge decomposition of their forces would need
// (REFERENCE.md 4 step 2, 7.3, 7.6). Rows carry a `model` column; the default model keeps the
// summary keys it had alone (common/model_outputs.hpp).
//
// Verdicts (issue 14): the design's "healthy" bands (common/hodge_verdict.hpp) applied to the
// reference diagnostic's ratios and to hodge_fit's decomposition of the same model's force head
// (hodge_fit's largest basis at hodge_fit's points, so the numbers are that study's), side by side
// in table_verdict.csv; certified_unhealthy counts the models the first certifies and the second
// does not.
//
// At every R sub-step the reference forms f_sol = (p+ - p-) / h, "decomposes"
// (total, cons, sol) = (force + f_sol, force, f_sol) and reports harmonic = total - cons - sol.
// Since the total is assembled from the two parts, the harmonic part is (a + b) - a - b: zero up
// to rounding of the scalar type. The study measures it over rollouts in double and in float (a
// rounding residue scales with the unit roundoff, a real residual would not), together with the
// conservative and solenoidal ratios the design asks to monitor and the Hodge loss
// mean(harmonic^2) that the training would minimise.
//
// What a real decomposition needs, measured on the same rollouts: (1) the "conservative" part is
// the force head, which is not the gradient of the potential head (the conservativity defect
// |force - grad Phi_eff| / |force|, grad by forward-mode Jets, integrators/fits/); (2) the
// "solenoidal" part is a rotation impulse that depends on the momentum, not a vector field of z.
// A decomposition must therefore fit a gradient and a divergence-free field to the force as a
// field of z: the least-squares fit of integrators/fits/hodge_fit.hpp, run by the study
// `hodge_fit` (results/hodge_fit/), which this study does not duplicate.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <optional>

#include "common/config_table.hpp"
#include "common/csv.hpp"
#include "common/distributed_for.hpp"
#include "common/fits_codec.hpp"
#include "common/hodge_verdict.hpp"
#include "common/model_outputs.hpp"
#include "common/figure.hpp"
#include "common/output_dir.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "common/provenance.hpp"
#include "common/rank_session.hpp"
#include "common/study_cli.hpp"
#include "common/summary.hpp"
#include "integrators/fits/ball_sampling.hpp"
#include "integrators/fits/conservativity_defect.hpp"
#include "integrators/fits/hodge_target.hpp"
#include "random/noise.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "model/sample_inputs.hpp"

namespace {

using namespace cwm;
using namespace cwm::study;
namespace fs = std::filesystem;

struct Config {
  int rollouts = 4;      // independent batches
  int batch = 32;
  int horizon = 16;
  double radius = 0.9;   // start radii uniform in [0, radius)
  std::string models;    // default: every model of results/model/models.json

  ConfigTable table() {
    return ConfigTable()
        .option("rollouts", rollouts, "independent rollout batches", CLI::PositiveNumber)
        .option("batch", batch, "samples per rollout", CLI::PositiveNumber)
        .option("horizon", horizon, "horizon H", CLI::PositiveNumber)
        .value("radius", radius)
        .models("models", models);
  }
};

// One (rollout, sample, t) of one scalar type: the reference's three ratios and its harmonic force.
struct StepRecord {  // plain numbers: the codec sends its bytes
  double harmonic = 0, conservative = 0, solenoidal = 0, harmonic_force_max = 0;
};

struct RolloutRecords {
  std::vector<StepRecord> dbl, flt;  // [b * H + t]
  double hodge_loss_dbl = 0, hodge_loss_flt = 0;  // mean(harmonic^2) over all elements
  fits::ConservativityDefect defect;              // at the double rollout's points
  Mat<double> z_points, rw_points;                // [B H, D], [B H, K]
  CWM_CODEC_FIELDS(dbl, flt, hodge_loss_dbl, hodge_loss_flt, defect, z_points, rw_points)
};

template <class T>
std::vector<StepRecord> records_of(const RolloutOutput<T>& o, Index D, double& hodge_loss) {
  std::vector<StepRecord> r(o.B * o.H);
  double sq = 0;
  for (Index b = 0; b < o.B; ++b)
    for (Index t = 0; t < o.H; ++t) {
      StepRecord& s = r[b * o.H + t];
      s.harmonic = double(o.hodge_harmonic_ratio(b, t));
      s.conservative = double(o.hodge_conservative_ratio(b, t));
      s.solenoidal = double(o.hodge_solenoidal_ratio(b, t));
      for (Index d = 0; d < D; ++d) {
        const double h = double(o.hodge_harmonic_forces(b, t * D + d));
        s.harmonic_force_max = std::max(s.harmonic_force_max, std::abs(h));
        sq += h * h;
      }
    }
  hodge_loss = sq / double(o.B * o.H * D);
  return r;
}

RolloutRecords run_rollout(const WorldModel<double>& m, const WorldModel<float>& mf, const Config& cfg,
                           std::uint64_t seed) {
  const ModelConfig& c = m.config();
  const Index B = cfg.batch, H = cfg.horizon, D = c.latent_dim, K = c.num_charts;
  const RolloutInputs in = sample_rollout_inputs(c, B, H, cfg.radius, derive_seed(seed, 0));
  RolloutRecords rec;
  PhiloxNoise<double> noise(derive_seed(seed, 1));
  const RolloutOutput<double> o = rollout(m, in.z0, in.actions, in.rw0, noise);
  rec.dbl = records_of(o, D, rec.hodge_loss_dbl);
  // The same inputs and draws in float: Philox gives the same normals, rounded to float.
  PhiloxNoise<float> noise_f(derive_seed(seed, 1));
  const RolloutOutput<float> of =
      rollout(mf, cast<float>(in.z0), cast<float>(in.actions), cast<float>(in.rw0), noise_f);
  rec.flt = records_of(of, D, rec.hodge_loss_flt);
  // The points and chart weights of every step: rw during step t is softmax(chart_logits_t).
  rec.z_points.resize(B * H, D), rec.rw_points.resize(B * H, K);
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < H; ++t) {
      rec.z_points.row(b * H + t) = o.z_trajectory.block(b, t * D, 1, D);
      rec.rw_points.row(b * H + t) = softmax_rows(Mat<double>(o.chart_logits.block(b, t * K, 1, K))).row(0);
    }
  rec.defect = fits::conservativity_defect(m, rec.z_points, rec.rw_points);
  return rec;
}

// hodge_fit's verdict on one model: its largest-basis decomposition of the force head at uniform
// chart weights and zero action, and the conservativity defect at the held-out points, with
// hodge_fit's own points and settings (hodge_verdict.hpp), so the numbers are hodge_fit's.
struct FitVerdict {
  std::optional<fits::HodgeFitResult> fit;  // no default state: set by fit_verdict()
  fits::ConservativityDefect defect;
  int phi_degree = 0, curl_degree = 0;
  CWM_CODEC_FIELDS(fit, defect, phi_degree, curl_degree)
};

FitVerdict fit_verdict(const StudyModel& m, bool quick, std::uint64_t study_seed) {
  fits::HodgeTargetSpec spec;
  spec.field = "world-model";
  spec.weights = m.weights.string();
  spec.part = "force";
  const fits::HodgeTarget t = fits::make_hodge_target(spec);
  const auto [p, q] = model_fit_bases(quick).back();
  const Index n = model_fit_samples(quick);
  const std::uint64_t seed = derive_seed(study_seed, 2);  // hodge_fit's seed of its model fits
  FitVerdict v;
  v.phi_degree = p, v.curl_degree = q;
  const fits::HodgeFitOptions o = model_fit_options(p, q, n, seed);
  v.fit.emplace(fits::fit_hodge(t.f, t.dim, o));
  const ModelConfig& c = t.model->config();
  v.defect = fits::conservativity_defect(*t.model, fits::sample_ball(n, c.latent_dim, o.radius, seed, 1),
                                         fits::chart_weights_row(c.num_charts, -1));
  return v;
}

// Everything measured on one model.
struct ModelRun {
  StudyModel model;
  ModelConfig config;
  std::vector<RolloutRecords> recs;  // [rollout]
  FitVerdict fit;
};

}  // namespace

int main(int argc, char** argv) {
  const RankSession ranks(argc, argv);
  Config cfg;
  const ConfigTable table = cfg.table();
  const StudyOptions opt = parse_cli(
      argc, argv, "hodge",
      "The reference Hodge diagnostic's harmonic ratio on each world model (identically zero up to rounding) "
      "beside what a real Helmholtz-Hodge decomposition needs, and the verdicts of both on each model",
      [&](CLI::App& app) { table.add_options(app); });
  return guarded("hodge", [&] {
    if (opt.quick) cfg.rollouts = 1, cfg.batch = 4, cfg.horizon = 4;
    const std::vector<StudyModel> models = select_models(cfg.models);
    std::vector<ModelRun> runs;
    std::vector<WorldModel<double>> dbl;
    std::vector<WorldModel<float>> flt;
    for (const StudyModel& m : models) {
      dbl.push_back(load_world_model(m.weights.string()));
      const ModelConfig& mc = dbl.back().config();
      if (!mc.use_boris) throw InputError("hodge: the model " + m.name + " has no curl field (use_boris false)");
      flt.emplace_back(mc, cast_params<float>(dbl.back().params(), mc));
      runs.push_back({m, mc, std::vector<RolloutRecords>(cfg.rollouts), {}});
    }
    OutputDir out(opt.out_dir);
    nlohmann::json config = table.json();
    config["models"] = models_config(models);
    const CsvHeader header = make_header(opt, config);

    // Every model sees the same rollout seeds, hence the same starts, actions and draws.
    const size_t nm = models.size(), nr = size_t(cfg.rollouts);
    Progress progress("hodge", nm * (nr + 1));
    // Two sweeps over the ranks (and threads): the rollouts, then one hodge_fit verdict per model.
    distributed_for(
        nm * nr, opt.threads,
        [&](size_t i) {
          runs[i / nr].recs[i % nr] = run_rollout(dbl[i / nr], flt[i / nr], cfg, derive_seed(opt.seed, i % nr));
          progress.advance();
        },
        [&](size_t i) { return std::tie(runs[i / nr].recs[i % nr]); });
    distributed_for(
        nm, opt.threads,
        [&](size_t k) {
          runs[k].fit = fit_verdict(models[k], opt.quick, opt.seed);
          progress.advance();
        },
        [&](size_t k) { return std::tie(runs[k].fit); });

    const Index H = cfg.horizon, B = cfg.batch;
    const double eps_d = std::numeric_limits<double>::epsilon(), eps_f = std::numeric_limits<float>::epsilon();
    CsvWriter steps(out.path("steps.csv"), header,
                    {"model", "scalar", "rollout", "sample", "t", "harmonic_ratio", "harmonic_over_eps",
                     "conservative_ratio", "solenoidal_ratio", "harmonic_force_max"});
    CsvWriter by_t(out.path("by_t.csv"), header,
                   {"model", "scalar", "t", "harmonic_ratio_max", "harmonic_ratio_mean", "conservative_ratio_mean",
                    "solenoidal_ratio_mean", "solenoidal_ratio_max", "unit_roundoff", "samples"});
    CsvWriter def(out.path("conservativity.csv"), header,
                  {"model", "rollout", "points", "force_rms", "learned_rms", "mismatch_rms", "defect", "defect_learned"});
    // Tables for the paper: the reference diagnostic in both precisions, and the two verdicts.
    CsvWriter tab(out.path("table_diagnostic.csv"), header,
                  {"model", "scalar", "unit roundoff", "max harmonic ratio", "max harmonic / roundoff",
                   "mean conservative ratio", "mean solenoidal ratio", "Hodge loss"});
    CsvHeader vh = header;
    vh.extra.emplace_back("digits", "3");
    CsvWriter verdicts(out.path("table_verdict.csv"), vh,
                       {"model", "reference: conservative", "reference: solenoidal", "reference: harmonic",
                        "reference verdict", "fit: conservative", "fit: solenoidal", "fit: residual", "defect",
                        "hodge_fit verdict"});
    const HodgeBands bands;
    Summary sum;
    int certified_unhealthy = 0;
    for (const ModelRun& run : runs) {
      const std::string& name = run.model.name;
      const std::vector<RolloutRecords>& recs = run.recs;
      struct Totals {
        double h_max = 0, h_mean = 0, c_mean = 0, s_mean = 0, s_max = 0, s_min = 1e300, f_max = 0, loss = 0;
        size_t n = 0;
      } tot[2];
      for (int k = 0; k < 2; ++k) {
        const std::string scalar = k == 0 ? "double" : "float";
        const double eps = k == 0 ? eps_d : eps_f;
        for (Index t = 0; t < H; ++t) {
          double hmax = 0, hmean = 0, cmean = 0, smean = 0, smax = 0;
          for (int r = 0; r < cfg.rollouts; ++r)
            for (Index b = 0; b < B; ++b) {
              const StepRecord& s = (k == 0 ? recs[r].dbl : recs[r].flt)[b * H + t];
              hmax = std::max(hmax, s.harmonic), smax = std::max(smax, s.solenoidal);
              hmean += s.harmonic, cmean += s.conservative, smean += s.solenoidal;
              tot[k].s_min = std::min(tot[k].s_min, s.solenoidal);
              tot[k].f_max = std::max(tot[k].f_max, s.harmonic_force_max);
            }
          const double n = double(cfg.rollouts * B);
          by_t.row({name, scalar, t, hmax, hmean / n, cmean / n, smean / n, smax, eps / 2, int(n)});
          tot[k].h_max = std::max(tot[k].h_max, hmax), tot[k].s_max = std::max(tot[k].s_max, smax);
          tot[k].h_mean += hmean, tot[k].c_mean += cmean, tot[k].s_mean += smean, tot[k].n += size_t(n);
        }
        for (int r = 0; r < cfg.rollouts; ++r) {
          tot[k].loss += (k == 0 ? recs[r].hodge_loss_dbl : recs[r].hodge_loss_flt) / cfg.rollouts;
          for (Index b = 0; b < B; ++b)
            for (Index t = 0; t < H; ++t) {
              const StepRecord& s = (k == 0 ? recs[r].dbl : recs[r].flt)[b * H + t];
              steps.row({name, scalar, r, b, t, s.harmonic, s.harmonic / eps, s.conservative, s.solenoidal,
                         s.harmonic_force_max});
            }
        }
      }

      // The conservativity defect per rollout batch (|.| are RMS over the batch's points).
      double mis2 = 0, f2 = 0, l2 = 0;
      size_t npts = 0;
      for (int r = 0; r < cfg.rollouts; ++r) {
        const auto& d = recs[r].defect;
        def.row({name, r, d.samples, d.force_rms, d.learned_rms, d.mismatch_rms, d.defect, d.defect_learned});
        mis2 += d.mismatch_rms * d.mismatch_rms * d.samples, f2 += d.force_rms * d.force_rms * d.samples;
        l2 += d.learned_rms * d.learned_rms * d.samples, npts += d.samples;
      }
      for (int k = 0; k < 2; ++k) {
        const double u = (k == 0 ? eps_d : eps_f) / 2;
        tab.row({name, k == 0 ? "double" : "float", u, tot[k].h_max, tot[k].h_max / u, tot[k].c_mean / tot[k].n,
                 tot[k].s_mean / tot[k].n, tot[k].loss});
      }

      // The two verdicts: the design's bands on the reference's ratios (means, largest harmonic)
      // and on the fitted fractions of the force head.
      const double c_mean = tot[0].c_mean / tot[0].n, s_mean = tot[0].s_mean / tot[0].n;
      const HodgeVerdict ref = hodge_verdict(c_mean, s_mean, tot[0].h_max, bands);
      const fits::HodgeFractions& fr = run.fit.fit->holdout;
      const HodgeVerdict fit = hodge_verdict(fr.conservative, fr.solenoidal, fr.residual, bands);
      verdicts.row({name, c_mean, s_mean, tot[0].h_max, ref.word(), fr.conservative, fr.solenoidal, fr.residual,
                    run.fit.defect.defect, fit.word()});
      if (ref.healthy && !fit.healthy) ++certified_unhealthy;

      ModelSummary ms(sum, run.model);
      ms.add("steps", tot[0].n, "rollout steps (sample x t) per scalar type");
      ms.add("harmonic_max", tot[0].h_max, "max harmonic ratio over the double rollouts");
      ms.add("harmonic_max_over_roundoff", tot[0].h_max / (eps_d / 2), "max harmonic ratio / unit roundoff (double)");
      ms.add("harmonic_max_float", tot[1].h_max, "max harmonic ratio over the float rollouts");
      ms.add("harmonic_max_float_over_roundoff", tot[1].h_max / (eps_f / 2), "max harmonic ratio / unit roundoff (float)");
      ms.add("harmonic_float_over_double", tot[1].h_max / tot[0].h_max, "float over double max harmonic ratio");
      ms.add("roundoff_float_over_double", eps_f / eps_d, "float over double unit roundoff");
      ms.add("harmonic_force_max", tot[0].f_max, "largest |component| of the harmonic force (double)");
      ms.add("hodge_loss", tot[0].loss, "the Hodge loss mean(harmonic^2) over the double rollouts");
      ms.add("hodge_loss_float", tot[1].loss, "the Hodge loss mean(harmonic^2) over the float rollouts");
      ms.add("conservative_mean", c_mean, "mean conservative ratio |force| / |force + f_sol|");
      ms.add("solenoidal_mean", s_mean, "mean solenoidal ratio |f_sol| / |force + f_sol|");
      ms.add("solenoidal_max", tot[0].s_max, "max solenoidal ratio");
      ms.add("solenoidal_min", tot[0].s_min, "min solenoidal ratio");
      ms.add("defect", std::sqrt(mis2 / f2), "conservativity defect |force - grad Phi_eff| / |force| (RMS over all points)");
      ms.add("defect_learned", std::sqrt(mis2 / l2),
             "conservativity defect relative to the learned part |force - grad Phi_eff| / |force - alpha dU|");
      ms.add("defect_points", npts, "points of the conservativity defect");
      ms.add("beta_curl", run.config.beta_curl, "the model's beta_curl");
      ms.add("reference_healthy", int(ref.healthy), "1 if the reference's ratios lie in the design's bands (" + ref.reason + ")");
      ms.add("decomposition_conservative", fr.conservative, "hodge_fit: held-out conservative fraction of the force head, largest basis");
      ms.add("decomposition_solenoidal", fr.solenoidal, "hodge_fit: held-out solenoidal fraction of the force head, largest basis");
      ms.add("decomposition_residual", fr.residual, "hodge_fit: held-out residual fraction of the force head, largest basis");
      ms.add("decomposition_defect", run.fit.defect.defect, "hodge_fit: conservativity defect at its held-out points, uniform charts");
      ms.add("decomposition_healthy", int(fit.healthy), "1 if the fitted fractions lie in the design's bands (" + fit.reason + ")");
    }
    steps.close();
    by_t.close();
    def.close();
    tab.close();
    verdicts.close();
    sum.add("models", nm, "world models the study ran on");
    sum.add("certified_unhealthy", certified_unhealthy,
            "models the reference diagnostic certifies healthy while the fitted decomposition does not");
    sum.add("band_conservative_lo", bands.conservative_lo, "design band: conservative ratio at least");
    sum.add("band_conservative_hi", bands.conservative_hi, "design band: conservative ratio at most");
    sum.add("band_solenoidal_lo", bands.solenoidal_lo, "design band: solenoidal ratio at least");
    sum.add("band_solenoidal_hi", bands.solenoidal_hi, "design band: solenoidal ratio at most");
    sum.add("band_harmonic_max", bands.harmonic_max, "design band: harmonic ratio below");
    sum.add("decomposition_phi_degree", runs.front().fit.phi_degree, "potential degree of the verdict's fit (hodge_fit's largest)", 2);
    sum.add("decomposition_curl_degree", runs.front().fit.curl_degree, "stream-function degree of the verdict's fit", 2);
    sum.add("decomposition_samples", model_fit_samples(opt.quick), "fit (and held-out) points of the verdict's fit", 4);
    sum.write(out, header);

    // Figures from by_t.csv, every model overlaid (their starts and draws are the same).
    const fs::path csv = out.path("by_t.csv");
    {
      Figure f;
      f.title = "reference Hodge diagnostic: harmonic ratio of the last sub-step of each t";
      f.x = {"rollout step t", "steps of N sub-steps", false, {}, {}};
      f.y = {"harmonic ratio |total - cons - sol| / |total|", "1", true, {}, {}};
      for (const char* s : {"double", "float"}) {
        for (const StudyModel& m : models)
          f.series.push_back({csv, "t", "harmonic_ratio_max", {model_row(m), {"scalar", s}}, "",
                              m.name + ", " + s + ": max over samples", Style::linespoints});
        f.series.push_back({csv, "t", "unit_roundoff", {model_row(models.front()), {"scalar", s}}, "",
                            std::string(s) + ": unit roundoff", Style::lines});
      }
      f.key = "center right";
      render(f, out.path("harmonic_ratio"));
    }
    {
      Figure f;
      f.title = "reference Hodge diagnostic: conservative and solenoidal ratios (double), design bands dashed";
      f.x = {"rollout step t", "steps of N sub-steps", false, {}, {}};
      f.y = {"ratio to |total|", "1", true, {}, {}};
      for (const StudyModel& m : models) {
        f.series.push_back({csv, "t", "conservative_ratio_mean", {model_row(m), {"scalar", "double"}}, "",
                            m.name + ": conservative, mean", Style::linespoints});
        f.series.push_back({csv, "t", "solenoidal_ratio_mean", {model_row(m), {"scalar", "double"}}, "",
                            m.name + ": solenoidal, mean", Style::linespoints});
        f.series.push_back({csv, "t", "solenoidal_ratio_max", {model_row(m), {"scalar", "double"}}, "",
                            m.name + ": solenoidal, max", Style::points});
      }
      for (double y : {bands.conservative_lo, bands.conservative_hi, bands.solenoidal_lo, bands.solenoidal_hi}) {
        char edge[32];
        std::snprintf(edge, sizeof edge, "band edge %g", y);
        f.slopes.push_back({0, 1, y, edge});
      }
      f.key = "below";  // twelve entries: beside the plot they would squeeze it
      render(f, out.path("ratios"));
    }
    for (const auto& name : out.commit()) std::cout << (opt.out_dir / name).string() << '\n';
  });
}
