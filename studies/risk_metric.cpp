// risk_metric: the questions REFERENCE.md 8 leaves open about the risk-adaptive metric
// (risk_metric_alpha = alpha_r > 0), answered where numbers can answer them (issue 13 item 5).
// Per step, at its start z: T = f f^T + (M - tr(M)/4 I), M = F (l F), l = lambda^-2(z);
// s = 1 + alpha_r ||T||_F; the drifts and the thermostat use lambda_r = lambda s, everything else
// the base lambda (integrators/substeps/risk_metric.hpp).
//
// R1 (conformal scalar vs "G proportional to T"). A conformal factor can equal "G proportional
// to T" only where T is a multiple of the identity. At points uniform in the ball (every listed
// model with its trained weights, uniform chart weights, zero action) the study measures
//   delta = ||T - (tr T / D) I||_F / ||T||_F    (0: T isotropic; 1: T traceless),
// the fraction of points where T has a negative eigenvalue (then "G = c T" is not a metric), and
// the share ||f f^T||_F / ||T||_F of the rank-one force part.
// R2 (base/adapted mix). The hyperbolic harmonic well Phi = 1/2 kappa rho^2 on the ball (D = 3, no
// curl, so s = 1 + alpha_r |f|^2 = 1 + alpha_r kappa^2 rho^2 lambda^2 is known in closed form; a
// harmonic well in z has no normalisable Gibbs law on the ball, common/hyperbolic_well.hpp)
// sampled with BAOAB at gamma > 0, T_c > 0 for several alpha_r, with two
// drifts: the reference's (seed) drift, which does not sample the base Gibbs law even at
// alpha_r = 0 (it lacks the metric's geometric force: results/sampling, preset "seed"), and the
// geodesic drift (BAOAB's own), which samples it to O(h^2) at alpha_r = 0 and under the risk metric
// runs the exact flow of the frozen adapted metric (substeps/drift.hpp). So the geodesic rows
// isolate what the metric mix does, and the seed rows show it on the reference's step. Compared:
// the sampled <rho^2> (standard error over independent particles) against the Gibbs laws of the
// base metric, exp(-Phi/T) lambda^D dz, and of the adapted one, exp(-Phi/T) (lambda s)^D dz
// (quadrature in rho up to the projection radius), and the kinetic temperature measured with the
// base lambda^-2 (what energy_var sees) and with the adapted lambda_r^-2.
// R3 (s frozen at the start point). Along the reference step's trajectories of each model with
// alpha_r set, the relative change |s(z_{n+1}) / s(z_n) - 1| of s over one step (the drift point
// z' where the reference reuses s lies inside the step), and the median s itself.
// R4 (the two parts of T against lambda). At fixed radii, the medians of ||f f^T||_F = |f|^2 and
// of ||M - tr(M)/4 I||_F, and their least-squares slopes in log lambda over the outer radii.
// What numbers cannot answer (what the metric was meant to be) is said in the paper section.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <iostream>

#include "common/config_table.hpp"
#include "common/csv.hpp"
#include "common/distributed_for.hpp"
#include "common/figure.hpp"
#include "common/fit.hpp"
#include "common/hyperbolic_well.hpp"
#include "common/model_outputs.hpp"
#include "common/output_dir.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "common/provenance.hpp"
#include "common/rank_session.hpp"
#include "common/start_states.hpp"
#include "common/study_cli.hpp"
#include "common/summary.hpp"
#include "common/uncertainty.hpp"
#include "integrators/fields/field_spec.hpp"
#include "integrators/fits/ball_sampling.hpp"
#include "integrators/fits/model_targets.hpp"
#include "integrators/schemes/integrate.hpp"
#include "random/noise.hpp"
#include "integrators/schemes/presets.hpp"
#include "integrators/substeps/risk_metric.hpp"
#include "integrators/substeps/variant_names.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "train/quantile.hpp"

namespace {

using namespace cwm;
using namespace cwm::study;
using train::quantile;

struct Config {
  std::string models;  // default: every model of results/model/models.json
  std::vector<double> alphas = {0.01, 0.1, 1.0};
  double alpha_headline = 0.1;  // upstream vla/config.py's wm_risk_metric_alpha
  // R1: points uniform in the ball.
  int points = 2000;
  double point_radius = 0.95;
  // R4: fixed radii, random directions.
  std::vector<double> radii = {0.05, 0.2, 0.4, 0.6, 0.8, 0.9, 0.95, 0.98, 0.99};
  int directions = 64;
  double slope_r_min = 0.6;  // R4 slopes over the radii >= this
  // R3: reference-step trajectories of each model with alpha_r set.
  int traj_batch = 16;
  long traj_steps = 300;
  double traj_r_min = 0.2, traj_r_max = 0.5, traj_speed = 0.2;
  // R2: harmonic well on the ball.
  int well_dim = 3;
  double well_kappa = 1.0, well_T = 0.2, well_gamma = 1.0, well_h = 0.05;
  std::vector<double> well_alphas = {0.0, 0.1, 0.3, 1.0};
  std::vector<std::string> well_drifts = {"seed", "geodesic"};
  int well_batch = 256;
  long well_burn = 1000, well_steps = 20000;

  ConfigTable table() {
    return ConfigTable()
        .models("models", models)
        .value("alphas", alphas)
        .value("alpha_headline", alpha_headline)
        .option("points", points, "R1: points uniform in the ball per model", CLI::PositiveNumber)
        .value("point_radius", point_radius)
        .value("radii", radii)
        .option("directions", directions, "R4: directions per radius", CLI::PositiveNumber)
        .value("slope_r_min", slope_r_min)
        .value("traj_batch", traj_batch)
        .option("traj_steps", traj_steps, "R3: reference steps per trajectory", CLI::PositiveNumber)
        .value("traj_r_min", traj_r_min)
        .value("traj_r_max", traj_r_max)
        .value("traj_speed", traj_speed)
        .value("well_dim", well_dim)
        .value("well_kappa", well_kappa)
        .value("well_T", well_T)
        .value("well_gamma", well_gamma)
        .value("well_h", well_h)
        .value("well_alphas", well_alphas)
        .value("well_drifts", well_drifts)
        .value("well_batch", well_batch)
        .option("well_burn", well_burn, "R2: burn-in steps", CLI::NonNegativeNumber)
        .option("well_steps", well_steps, "R2: sampled steps", CLI::PositiveNumber);
  }
};

// ---- the risk tensor at points of a model ----

// Per point: ||T||_F, its two parts, R1's delta, whether T has a negative eigenvalue, and s.
struct TensorAt {
  std::vector<double> norm, force_part, curl_part, delta, share, s;
  std::vector<bool> negative;
  CWM_CODEC_FIELDS(norm, force_part, curl_part, delta, share, s, negative)
};

TensorAt tensor_at(const WorldModel<double>& m, const Mat<double>& z, double alpha) {
  const ModelConfig& c = m.config();
  const Index B = z.rows(), D = c.latent_dim;
  const fits::FixedContextModelField<double> field(m, fits::chart_weights_row(c.num_charts, -1),
                                                   Mat<double>::Zero(1, c.action_width()));
  FieldValues<double> v;
  field.evaluate(z, v);
  Mat<double> F;
  if (c.use_boris) field.curl(z, F);
  // The step's own tensor and scale (reference factors, as the rollout uses).
  const Mat<double> T = risk_tensor(z, v.force, c.use_boris ? &F : nullptr, Geometry());
  const Vec<double> s = risk_scale(T, alpha);
  TensorAt out;
  for (Index b = 0; b < B; ++b) {
    Mat<double> Tb(D, D);
    for (Index i = 0; i < D; ++i)
      for (Index j = 0; j < D; ++j) Tb(i, j) = T(b, i * D + j);
    const double n = Tb.norm(), f2 = v.force.row(b).squaredNorm();
    const Mat<double> curl_part = Tb - v.force.row(b).transpose() * v.force.row(b);
    const double iso = Tb.trace() / double(D);
    out.norm.push_back(n);
    out.force_part.push_back(f2);
    out.curl_part.push_back(curl_part.norm());
    out.delta.push_back((Tb - iso * Mat<double>::Identity(D, D)).norm() / std::max(n, 1e-300));
    out.share.push_back(f2 / std::max(n, 1e-300));
    const Eigen::SelfAdjointEigenSolver<Mat<double>> eig(Tb, Eigen::EigenvaluesOnly);
    // Negative beyond rounding relative to the largest eigenvalue.
    out.negative.push_back(eig.eigenvalues().minCoeff() < -1e-12 * std::max(eig.eigenvalues().cwiseAbs().maxCoeff(), 1e-300));
    out.s.push_back(s(b));
  }
  return out;
}

double fraction(const std::vector<bool>& v) {
  return double(std::count(v.begin(), v.end(), true)) / double(std::max<size_t>(v.size(), 1));
}

// ---- R3: s along reference-step trajectories ----

struct FreezeStats {  // plain numbers: the codec sends its bytes
  double s_median = 0, s_max = 0, change_median = 0, change_q95 = 0, change_max = 0, clamp_fraction = 0;
};

FreezeStats freeze_error(const WorldModel<double>& base, double alpha, const Config& cfg, std::uint64_t seed) {
  ModelConfig c = base.config();
  c.risk_metric_alpha = alpha;
  const WorldModel<double> m(c, base.params());
  StepParams par = reference_step_params(m);
  apply_variants(par, find_preset("seed")->variants);
  Stepper<double> stepper(find_preset("seed")->scheme(), par);
  const fits::FixedContextModelField<double> field(m, fits::chart_weights_row(c.num_charts, -1),
                                                   Mat<double>::Zero(1, c.action_width()));
  const Start st = make_start(cfg.traj_batch, c.latent_dim, cfg.traj_r_min, cfg.traj_r_max, cfg.traj_speed, seed);
  Mat<double> z = st.z0, p = st.p0;
  PhiloxNoise<double> noise(derive_seed(seed, 1));
  std::vector<Mat<double>> zs = {z};
  integrate(stepper, z, p, field, noise, cfg.traj_steps, [&](const StepState<double>&) { zs.push_back(z); });
  const Index B = z.rows(), D = c.latent_dim;
  Mat<double> Z(B * Index(zs.size()), D);
  for (size_t n = 0; n < zs.size(); ++n) Z.middleRows(Index(n) * B, B) = zs[n];
  const TensorAt t = tensor_at(m, Z, alpha);
  std::vector<double> change, s_all;
  long clamped = 0;
  for (size_t n = 0; n < zs.size(); ++n)
    for (Index b = 0; b < B; ++b) {
      const size_t r = n * size_t(B) + size_t(b);
      s_all.push_back(t.s[r]);
      if (zs[n].row(b).norm() >= geom::kProjectRadius * (1 - 1e-12)) ++clamped;
      if (n + 1 < zs.size()) change.push_back(std::abs(t.s[r + size_t(B)] / t.s[r] - 1));
    }
  FreezeStats f;
  f.s_median = quantile(s_all, 0.5), f.s_max = quantile(s_all, 1.0);
  f.change_median = quantile(change, 0.5), f.change_q95 = quantile(change, 0.95), f.change_max = quantile(change, 1.0);
  f.clamp_fraction = double(clamped) / double(s_all.size());
  return f;
}

// ---- R2: the harmonic well ----

struct WellResult {  // plain numbers: the codec sends its bytes
  double rho2_sampled = 0, rho2_se = 0, rho2_base = 0, rho2_adapted = 0, kin_base = 0, kin_adapted = 0, s_mean = 0;
  double clamped = 0;  // fraction of the samples at the projection radius
  double k_eff = 0, k_eff_lo = 0, k_eff_hi = 0;  // effective_exponent of the sampled <rho^2> and of it -+ 2 se
  long samples = 0;
};

// s at geodesic radius rho: |f| = |grad Phi| = kappa rho lambda (coordinate norm), lambda = 2 cosh^2(rho/2).
double well_scale(double kappa, double alpha, double rho) {
  const double lam = 2 * std::pow(std::cosh(rho / 2), 2), f = kappa * rho * lam;
  return 1 + alpha * f * f;
}

// <rho^2> under sinh^(D-1)(rho) exp(-kappa rho^2 / (2T)) s(rho)^k on [0, rho(0.99)] (k = 0: the base
// metric's Gibbs law; k = D: the adapted metric's, (lambda s)^D dz), by the midpoint rule.
double gibbs_rho2(const Config& cfg, double alpha, double k, int n = 200000) {
  const int D = cfg.well_dim;
  const double R = 2 * std::atanh(geom::kProjectRadius);
  double num = 0, den = 0;
  for (int i = 0; i < n; ++i) {
    const double rho = (i + 0.5) * R / n;
    const double w = std::pow(std::sinh(rho), D - 1) * std::exp(-0.5 * cfg.well_kappa * rho * rho / cfg.well_T) *
                     std::pow(well_scale(cfg.well_kappa, alpha, rho), k);
    num += w * rho * rho, den += w;
  }
  return num / den;
}

// The exponent k for which the law sinh^(D-1)(rho) exp(-Phi/T) s^k has the given <rho^2> (0: the
// base law, D: the adapted one), by bisection on [-10 D, 10 D] (<rho^2> grows with k when alpha > 0);
// NaN when alpha = 0 (s = 1: every k gives the same law) or the target is outside the bracket.
double effective_exponent(const Config& cfg, double alpha, double rho2) {
  const double lo0 = -10.0 * cfg.well_dim, hi0 = 10.0 * cfg.well_dim;
  if (!(alpha > 0) || !std::isfinite(rho2)) return std::nan("");
  auto f = [&](double k) { return gibbs_rho2(cfg, alpha, k, 20000) - rho2; };
  double lo = lo0, hi = hi0;
  if (f(lo) > 0 || f(hi) < 0) return std::nan("");
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

WellResult run_well(const Config& cfg, double alpha, DriftVariant drift, std::uint64_t seed) {
  const int D = cfg.well_dim;
  StepParams par;
  par.h = cfg.well_h, par.gamma = cfg.well_gamma, par.T_c = cfg.well_T, par.risk_metric_alpha = alpha;
  apply_variants(par, find_preset("BAOAB")->variants);
  par.drift = drift;
  Stepper<double> stepper(find_preset("BAOAB")->scheme(), par);
  const HyperbolicWell<double> field(D, cfg.well_kappa);
  PhiloxNoise<double> noise(seed);
  Mat<double> z(cfg.well_batch, D), p(cfg.well_batch, D);
  noise.normal(z), noise.normal(p);
  // Start at the base law's scale: rho ~ sqrt(D T / kappa), momenta N(0, T lambda^2).
  const double rho0 = std::sqrt(D * cfg.well_T / cfg.well_kappa), r0 = std::tanh(rho0 / 2);
  for (Index b = 0; b < z.rows(); ++b) {
    z.row(b) *= r0 / std::max(z.row(b).norm(), 1e-12);
    p.row(b) *= std::sqrt(cfg.well_T) * 2 / (1 - r0 * r0);
  }
  WellResult w;
  std::vector<double> rho2_particle(size_t(z.rows()), 0.0);  // each particle's time average: independent
  long clamped = 0;
  integrate(stepper, z, p, field, noise, cfg.well_burn + cfg.well_steps, [&](const StepState<double>& st) {
    if (st.step <= cfg.well_burn) return;
    for (Index b = 0; b < z.rows(); ++b) {
      const double r2 = z.row(b).squaredNorm(), rho = 2 * std::atanh(std::sqrt(r2));
      const double g = std::pow((1 - r2) / 2, 2), s = well_scale(cfg.well_kappa, alpha, rho);
      rho2_particle[size_t(b)] += rho * rho;
      w.kin_base += g * p.row(b).squaredNorm() / D;
      w.kin_adapted += g / (s * s) * p.row(b).squaredNorm() / D;
      w.s_mean += s;
      if (std::sqrt(r2) >= geom::kProjectRadius * (1 - 1e-12)) ++clamped;
      ++w.samples;
    }
  });
  const double n = double(w.samples);
  for (double& v : rho2_particle) v /= double(cfg.well_steps);
  const MeanInterval rho2 = replica_interval(rho2_particle);
  w.rho2_sampled = rho2.mean, w.rho2_se = rho2.se;
  w.kin_base /= n * cfg.well_T, w.kin_adapted /= n * cfg.well_T, w.s_mean /= n;
  w.clamped = double(clamped) / n;
  w.rho2_base = gibbs_rho2(cfg, alpha, 0);
  w.rho2_adapted = gibbs_rho2(cfg, alpha, D);
  w.k_eff = effective_exponent(cfg, alpha, w.rho2_sampled);
  w.k_eff_lo = effective_exponent(cfg, alpha, w.rho2_sampled - 2 * w.rho2_se);
  w.k_eff_hi = effective_exponent(cfg, alpha, w.rho2_sampled + 2 * w.rho2_se);
  return w;
}

std::string alpha_key(double a) {
  std::string k = fields::format_param(a);
  for (char& ch : k)
    if (ch == '.') ch = 'p';
  return k;
}

}  // namespace

int main(int argc, char** argv) {
  const RankSession ranks(argc, argv);
  Config cfg;
  const ConfigTable table = cfg.table();
  const StudyOptions opt = parse_cli(
      argc, argv, "risk_metric",
      "The risk-adaptive metric's open questions (REFERENCE.md 8, R1-R4): the conformal scalar against "
      "\"G proportional to T\", the base/adapted metric mix in sampling, s frozen at the step's start, and how "
      "the two parts of T scale with lambda",
      [&](CLI::App& app) { table.add_options(app); });
  return guarded("risk_metric", [&] {
    if (opt.quick) {
      cfg.points = 100, cfg.directions = 8, cfg.traj_batch = 4, cfg.traj_steps = 30;
      cfg.well_batch = 32, cfg.well_burn = 200, cfg.well_steps = 500;
    }
    const std::vector<StudyModel> models = select_models(cfg.models);
    const size_t nm = models.size();
    std::vector<WorldModel<double>> wm;
    for (const StudyModel& m : models) wm.push_back(load_world_model(m.weights.string()));

    Progress progress("risk_metric", nm * (2 + cfg.alphas.size()) + cfg.well_drifts.size() * cfg.well_alphas.size());
    // R1 and R4 per model at the headline alpha (T and delta do not depend on alpha, s does).
    std::vector<TensorAt> uniform(nm);
    std::vector<std::vector<TensorAt>> shells(nm);
    // Each sweep runs over the ranks (and threads), its results gathered in item order.
    distributed_for(
        nm, opt.threads,
        [&](size_t k) {
          const int D = wm[k].config().latent_dim;
          uniform[k] = tensor_at(wm[k], fits::sample_ball(cfg.points, D, cfg.point_radius, derive_seed(opt.seed, 1)),
                                 cfg.alpha_headline);
          progress.advance();
          Mat<double> dirs = fits::sample_ball(cfg.directions, D, 1.0, derive_seed(opt.seed, 2));
          for (Index b = 0; b < dirs.rows(); ++b) dirs.row(b) /= dirs.row(b).norm();
          for (double r : cfg.radii) shells[k].push_back(tensor_at(wm[k], Mat<double>(r * dirs), cfg.alpha_headline));
          progress.advance();
        },
        [&](size_t k) { return std::tie(uniform[k], shells[k]); });
    // R3 per model and alpha (the same starts and draws for every alpha).
    std::vector<FreezeStats> freeze(nm * cfg.alphas.size());
    distributed_for(
        freeze.size(), opt.threads,
        [&](size_t i) {
          freeze[i] = freeze_error(wm[i / cfg.alphas.size()], cfg.alphas[i % cfg.alphas.size()], cfg, derive_seed(opt.seed, 3));
          progress.advance();
        },
        [&](size_t i) { return std::tie(freeze[i]); });
    // R2 per drift and alpha (the same draws for every alpha and drift).
    std::vector<DriftVariant> drifts;
    for (const std::string& d : cfg.well_drifts) drifts.push_back(parse_drift_variant(d));
    const size_t na = cfg.well_alphas.size();
    std::vector<WellResult> well(drifts.size() * na);
    distributed_for(
        well.size(), opt.threads,
        [&](size_t i) {
          well[i] = run_well(cfg, cfg.well_alphas[i % na], drifts[i / na], derive_seed(opt.seed, 4));
          progress.advance();
        },
        [&](size_t i) { return std::tie(well[i]); });

    OutputDir out(opt.out_dir);
    nlohmann::json config = table.json();
    config["models"] = models_config(models);
    const CsvHeader header = make_header(opt, config);
    Summary sum;
    sum.add("models", nm, "world models the study ran on");
    sum.add("alpha_headline", cfg.alpha_headline, "alpha_r of the R1/R4 scales and the table", 2);
    {
      CsvWriter csv(out.path("shells.csv"), header,
                    {"model", "r", "lambda", "force_part_median", "curl_part_median", "norm_median", "delta_median",
                     "force_share_median", "negative_fraction", "s_median"});
      for (size_t k = 0; k < nm; ++k)
        for (size_t j = 0; j < cfg.radii.size(); ++j) {
          const TensorAt& t = shells[k][j];
          const double r = cfg.radii[j];
          csv.row({models[k].name, r, 2 / (1 - r * r), quantile(t.force_part, 0.5), quantile(t.curl_part, 0.5),
                   quantile(t.norm, 0.5), quantile(t.delta, 0.5), quantile(t.share, 0.5), fraction(t.negative),
                   quantile(t.s, 0.5)});
        }
      csv.close();
    }
    {
      CsvWriter csv(out.path("freeze.csv"), header,
                    {"model", "alpha", "s_median", "s_max", "change_median", "change_q95", "change_max", "clamp_fraction"});
      for (size_t i = 0; i < freeze.size(); ++i) {
        const FreezeStats& f = freeze[i];
        csv.row({models[i / cfg.alphas.size()].name, cfg.alphas[i % cfg.alphas.size()], f.s_median, f.s_max,
                 f.change_median, f.change_q95, f.change_max, f.clamp_fraction});
      }
      csv.close();
    }
    {
      CsvWriter csv(out.path("well.csv"), header,
                    {"drift", "alpha", "samples", "particles", "rho2_sampled", "rho2_se", "rho2_base_gibbs",
                     "rho2_adapted_gibbs", "kinetic_base_over_T", "kinetic_adapted_over_T", "s_mean", "clamped_fraction", "k_eff",
                     "k_eff_lo", "k_eff_hi"});
      for (size_t i = 0; i < well.size(); ++i) {
        const WellResult& w = well[i];
        const std::string drift = to_string(drifts[i / na]);
        const double alpha = cfg.well_alphas[i % na];
        csv.row({drift, alpha, w.samples, cfg.well_batch, w.rho2_sampled, w.rho2_se, w.rho2_base, w.rho2_adapted,
                 w.kin_base, w.kin_adapted, w.s_mean, w.clamped, w.k_eff, w.k_eff_lo, w.k_eff_hi});
        const std::string a = "well_" + drift + "_a" + alpha_key(alpha);
        const std::string at = " (hyperbolic well, " + drift + " drift, alpha_r = " + fields::format_param(alpha) + ")";
        sum.add(a + "_rho2_sampled", w.rho2_sampled, "R2: sampled <rho^2> (digits its standard error supports)" + at,
                supported_digits(w.rho2_sampled, w.rho2_se));
        sum.add(a + "_rho2_se", w.rho2_se, "R2: standard error of the sampled <rho^2> over the particles" + at, 2);
        sum.add(a + "_rho2_base", w.rho2_base, "R2: <rho^2> of the base metric's Gibbs law" + at);
        sum.add(a + "_rho2_adapted", w.rho2_adapted, "R2: <rho^2> of the adapted metric's Gibbs law" + at);
        sum.add(a + "_clamped", w.clamped, "R2: fraction of the samples at the projection radius" + at, 2);
        if (alpha > 0) {
          sum.add(a + "_k_eff", w.k_eff, "R2: k with <rho^2> of exp(-Phi/T) lambda^D s^k dz = the sampled one (0 base, D adapted)" + at, 2);
          sum.add(a + "_k_eff_lo", w.k_eff_lo, "R2: k_eff of the sampled <rho^2> - 2 se" + at, 2);
          sum.add(a + "_k_eff_hi", w.k_eff_hi, "R2: k_eff of the sampled <rho^2> + 2 se" + at, 2);
        }
        sum.add(a + "_kinetic_base", w.kin_base, "R2: <lambda^-2 |p|^2> / (D T), base metric (what energy_var sees)" + at);
        sum.add(a + "_kinetic_adapted", w.kin_adapted, "R2: <lambda_r^-2 |p|^2> / (D T), adapted metric" + at);
        sum.add(a + "_s_mean", w.s_mean, "R2: mean s over the samples" + at);
      }
      csv.close();
    }
    sum.add("well_t", cfg.well_T, "R2: temperature of the harmonic well", 2);
    sum.add("well_kappa", cfg.well_kappa, "R2: stiffness kappa of the hyperbolic well", 2);
    sum.add("well_h", cfg.well_h, "R2: step size of the well's BAOAB runs", 2);
    sum.add("well_dim", cfg.well_dim, "R2: dimension of the harmonic well", 2);
    for (size_t k = 0; k < nm; ++k) {
      ModelSummary ms(sum, models[k]);
      const TensorAt& u = uniform[k];
      ms.add("delta_median", quantile(u.delta, 0.5), "R1: median ||T - tr(T)/D I||_F / ||T||_F at points uniform in the ball");
      ms.add("delta_min", quantile(u.delta, 0.0), "R1: smallest ||T - tr(T)/D I||_F / ||T||_F at those points");
      ms.add("negative_fraction", fraction(u.negative), "R1: fraction of the points where T has a negative eigenvalue");
      ms.add("force_share_median", quantile(u.share, 0.5), "R1: median ||f f^T||_F / ||T||_F at those points");
      ms.add("norm_median", quantile(u.norm, 0.5), "median ||T||_F at those points");
      ms.add("s_median", quantile(u.s, 0.5), "median s at those points, alpha_r = alpha_headline");
      // R4: slopes over the outer radii.
      std::vector<double> lam, fp, cp;
      for (size_t j = 0; j < cfg.radii.size(); ++j)
        if (cfg.radii[j] >= cfg.slope_r_min) {
          lam.push_back(2 / (1 - cfg.radii[j] * cfg.radii[j]));
          fp.push_back(quantile(shells[k][j].force_part, 0.5));
          cp.push_back(quantile(shells[k][j].curl_part, 0.5));
        }
      ms.add("force_part_slope", log_log_fit(lam, fp).slope, "R4: slope of log median |f|^2 against log lambda (outer radii)", 2);
      ms.add("curl_part_slope", log_log_fit(lam, cp).slope,
             "R4: slope of log median ||M - tr(M)/4 I||_F against log lambda (outer radii)", 2);
      ms.add("force_share_outer", quantile(shells[k].back().share, 0.5),
             "R4: median ||f f^T||_F / ||T||_F at the outermost radius");
      ms.add("force_share_inner", quantile(shells[k].front().share, 0.5),
             "R4: median ||f f^T||_F / ||T||_F at the innermost radius");
      for (size_t a = 0; a < cfg.alphas.size(); ++a) {
        const FreezeStats& f = freeze[k * cfg.alphas.size() + a];
        const std::string key = "freeze_a" + alpha_key(cfg.alphas[a]);
        const std::string at = " (reference step, alpha_r = " + fields::format_param(cfg.alphas[a]) + ")";
        ms.add(key + "_change_median", f.change_median, "R3: median |s(z_n+1) / s(z_n) - 1| over one step" + at);
        ms.add(key + "_change_q95", f.change_q95, "R3: 95th percentile of that change" + at);
        ms.add(key + "_change_max", f.change_max, "R3: largest change" + at);
        ms.add(key + "_s_median", f.s_median, "R3: median s along the trajectories" + at);
        ms.add(key + "_clamp_fraction", f.clamp_fraction, "R3: fraction of trajectory points at the projection radius" + at);
      }
    }
    sum.write(out, header);
    write_models_table(out.path("table_models.csv"), header, sum, models,
                       {{"R1: median delta", "delta_median"},
                        {"R1: T indefinite", "negative_fraction"},
                        {"R1: force share", "force_share_median"},
                        {"median s", "s_median"},
                        {"R3: median |ds|/s", "freeze_a" + alpha_key(cfg.alpha_headline) + "_change_median"},
                        {"R4: slope |f|^2", "force_part_slope"},
                        {"R4: slope curl part", "curl_part_slope"}},
                       2);

    for (size_t k = 0; k < nm; ++k) {
      Figure fig;
      fig.title = "risk tensor parts against lambda, model " + models[k].name + " (medians over directions)";
      fig.x = {"conformal factor lambda", "", true, {}, {}};
      fig.y = {"Frobenius norm", "", true, {}, {}};
      const std::vector<std::pair<std::string, std::string>> w = {model_row(models[k])};
      fig.series.push_back({out.path("shells.csv"), "lambda", "force_part_median", w, "", "|f f^T| = |f|^2"});
      fig.series.push_back({out.path("shells.csv"), "lambda", "curl_part_median", w, "", "|M - tr(M)/4 I|"});
      fig.series.push_back({out.path("shells.csv"), "lambda", "norm_median", w, "", "|T|"});
      fig.key = "top left";
      render(fig, out.path(model_name_of(models[k], "tensor_parts")));
    }
    for (const auto& name : out.commit()) std::cout << (opt.out_dir / name).string() << '\n';
  });
}
