// sampling: the invariant law each scheme samples, against the exact one, as a function of dt.
//
// Part 1: the flat harmonic oscillator (metric flat, Phi = 1/2 omega^2 x^2, D = 1). Every scheme
// is a linear map with additive Gaussian noise, s_{n+1} = M s_n + noise, so its stationary
// covariance solves the discrete Lyapunov equation Sigma = M Sigma M^T + Q, solved here with
// Eigen ((I - M (x) M) vec Sigma = vec Q) for any scheme string. With eta = h^2 omega^2 / 4 the
// closed forms at the end of a step are (derivations in the paper section):
//   BAOAB   <x^2> = kT / omega^2                 <p^2> = kT (1 - eta)
//   ABOBA   <x^2> = kT / omega^2                 <p^2> = kT / (1 - eta)
//   OBABO   <x^2> = kT / (omega^2 (1 - eta))     <p^2> = kT
//   BABO    <x^2> = kT / (omega^2 (1 - eta))     <p^2> = kT
//   seed    <x^2> = kT / (1.5 omega^2)           <p^2> = kT (1 - 4 eta / 3)
// independent of gamma. The Lyapunov solution is checked against them, and long thermostatted
// runs (independent replicas) are checked against both.
//
// Part 2: the Poincare ball (D = 3) with the hyperbolic harmonic well Phi = 1/2 kappa rho^2,
// rho = 2 atanh|z| the geodesic distance from the origin. Its Boltzmann law
// exp(-(Phi + 1/2 lambda^-2 |p|^2) / T) dz dp has the configurational marginal
// lambda^D exp(-Phi / T) dz, i.e. in geodesic polar coordinates sinh^2(rho) exp(-rho^2 / (2 s^2))
// d rho dOmega with s^2 = T / kappa, normalisable and in closed form (erf). (A harmonic well in
// z, Phi = 1/2 omega^2 |z|^2, is bounded on the ball, and lambda^D exp(-Phi/T) is not integrable
// near the boundary for any D >= 1: it has no Boltzmann law to compare with.) The study compares
// the radius histogram with the exact bin probabilities, <rho^2> with its closed form, and the
// kinetic temperature <lambda^-2 |p|^2> / D and configurational temperature
// <|grad Phi|_g^2> / <Laplace-Beltrami Phi> (both equal T under the exact law) with T.
#include <algorithm>
#include <cstdio>
#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <numbers>
#include <unsupported/Eigen/KroneckerProduct>

#include "common/config_table.hpp"
#include "common/csv.hpp"
#include "common/figure.hpp"
#include "common/flat_oscillator.hpp"
#include "common/hyperbolic_well.hpp"
#include "common/output_dir.hpp"
#include "common/distributed_for.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "common/scheme_options.hpp"
#include "common/provenance.hpp"
#include "common/study_cli.hpp"
#include "common/summary.hpp"
#include "common/uncertainty.hpp"
#include "integrators/fields/analytic.hpp"
#include "random/noise.hpp"
#include "integrators/schemes/presets.hpp"
#include "integrators/schemes/integrate.hpp"
#include "integrators/substeps/variant_names.hpp"

namespace {

using namespace cwm;
using namespace cwm::study;
namespace fs = std::filesystem;

const std::vector<std::string> kSchemes = {"BAOAB", "ABOBA", "OBABO", "BABO", "seed"};
// On the ball also the seed step with the exact geodesic drift and exact factors: it separates
// the two ways the seed step departs from Langevin dynamics (1.5 h of kick, and a drift that
// leaves p unchanged). On the flat metric every drift is the same, so it would repeat `seed`.
const std::string kSeedGeodesic = "seed-geodesic";
const std::vector<std::string> kBallSchemes = {"BAOAB", "ABOBA", "OBABO", "BABO", "seed", kSeedGeodesic};

std::string preset_of(const std::string& s) { return s == kSeedGeodesic ? "seed" : s; }
SchemeVariants variants_of(const std::string& s) {
  SchemeVariants v = find_preset(preset_of(s))->variants;
  if (s == kSeedGeodesic) v.drift = DriftVariant::Geodesic, v.factors = MetricFactors::Exact;
  return v;
}

struct Config {
  // Part 1.
  double omega = 1.0, kT = 1.0, gamma = 1.0;
  std::vector<double> flat_dts = {0.1, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5};
  int flat_batch = 64;
  long flat_steps = 20000, flat_burn = 1000;
  // Part 2.
  int dim = 3;
  double kappa = 1.0, T = 0.5, ball_gamma = 1.0;
  std::vector<double> ball_dts = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8};
  int ball_batch = 16;
  long ball_steps = 10000, ball_burn = 1000;
  int bins = 40;                 // radius histogram bins on [0, r_hist_max)
  double r_hist_max = 0.96;
  double hist_dt = 0.4;          // the dt of the histogram figure
  int replicas = 8;

  ConfigTable table() {
    return ConfigTable()
        .value("omega", omega)
        .value("kT", kT)
        .value("gamma", gamma)
        .value("flat_dts", flat_dts)
        .value("flat_batch", flat_batch)
        .option("flat_steps", flat_steps, "steps per flat replica after burn-in")
        .value("flat_burn", flat_burn)
        .value("dim", dim)
        .value("kappa", kappa)
        .value("T", T)
        .value("ball_gamma", ball_gamma)
        .value("ball_dts", ball_dts)
        .value("ball_batch", ball_batch)
        .option("ball_steps", ball_steps, "steps per ball replica after burn-in")
        .value("ball_burn", ball_burn)
        .value("bins", bins)
        .value("r_hist_max", r_hist_max)
        .value("hist_dt", hist_dt)
        .option("replicas", replicas, "independent replicas per scheme and dt", CLI::Range(2, 1000))
        .constant("schemes", kSchemes)
        .constant("ball_schemes", kBallSchemes)
        .constant("min_length", 0.0);
  }
};

// ---- Part 1: the linear map and its stationary covariance ----

struct LinearStep {
  Eigen::Matrix2d M = Eigen::Matrix2d::Identity();
  Eigen::Matrix2d Q = Eigen::Matrix2d::Zero();  // covariance of the noise added over one step
};

// The composed map of one step of `scheme` on (x, p) for Phi = 1/2 omega^2 x^2, flat metric: each
// letter's harmonic map from the letter table (integrators/schemes/letter_forwards.hpp).
LinearStep linear_step(const Scheme& scheme, double h, double omega, double gamma, double kT) {
  LinearStep s;
  const HarmonicOscillator osc{omega, gamma, kT};
  for (const SubStep& st : scheme.steps) {
    const HarmonicMap map = harmonic_map(st.op);
    if (!map) throw std::invalid_argument(std::string("unknown sub-step '") + st.op + "'");
    Eigen::Matrix2d L = Eigen::Matrix2d::Identity();
    Eigen::Matrix2d W = Eigen::Matrix2d::Zero();
    map(st.fraction * h, osc, L, W);
    s.M = L * s.M;
    s.Q = L * s.Q * L.transpose() + W;
  }
  return s;
}

// Sigma = M Sigma M^T + Q, by (I - M (x) M) vec Sigma = vec Q (column-major vec).
Eigen::Matrix2d stationary_covariance(const LinearStep& s) {
  const Eigen::Matrix4d K = Eigen::Matrix4d::Identity() - Eigen::Matrix4d(Eigen::kroneckerProduct(s.M, s.M));
  const Eigen::Vector4d q = Eigen::Map<const Eigen::Vector4d>(s.Q.data());
  const Eigen::Vector4d v = K.fullPivLu().solve(q);
  return Eigen::Map<const Eigen::Matrix2d>(v.data());
}

// The closed forms (<x^2>, <p^2>) of the header.
std::pair<double, double> closed_form(const std::string& scheme, double h, double omega, double kT) {
  const double eta = h * h * omega * omega / 4, w2 = omega * omega;
  if (scheme == "BAOAB") return {kT / w2, kT * (1 - eta)};
  if (scheme == "ABOBA") return {kT / w2, kT / (1 - eta)};
  if (scheme == "OBABO" || scheme == "BABO") return {kT / (w2 * (1 - eta)), kT};
  if (scheme == "seed") return {kT / (1.5 * w2), kT * (1 - 4 * eta / 3)};
  // A user's scheme string: the Lyapunov solution is exact for it, but there is no closed form.
  return {std::nan(""), std::nan("")};
}

// ---- Part 2: the hyperbolic harmonic well ----

// The exact radial law in rho for D = 3: density sinh^2(rho) exp(-rho^2 / (2 s^2)) / Z.
struct RadialLaw {
  double s;  // s^2 = T / kappa
  // int_0^R e^{+-2 rho - rho^2 / (2 s^2)} d rho = e^{2 s^2} s sqrt(pi/2) [erf((R -+ 2 s^2) / (s sqrt 2)) +- erf(2 s^2 / (s sqrt 2))]
  double cdf_unnormalised(double R) const {
    const double a = s * std::sqrt(std::numbers::pi / 2), e = std::exp(2 * s * s), k = s * std::sqrt(2.0);
    const double plus = e * a * (std::erf((R - 2 * s * s) / k) + std::erf(2 * s * s / k));
    const double minus = e * a * (std::erf((R + 2 * s * s) / k) - std::erf(2 * s * s / k));
    const double gauss = a * std::erf(R / k);
    return 0.25 * (plus + minus) - 0.5 * gauss;  // int_0^R (cosh(2 rho) - 1) / 2 e^{...}
  }
  double Z() const { return s * std::sqrt(2 * std::numbers::pi) / 4 * (std::exp(2 * s * s) - 1); }
  double cdf(double R) const { return cdf_unnormalised(R) / Z(); }
  double density(double rho) const { return std::pow(std::sinh(rho), 2) * std::exp(-rho * rho / (2 * s * s)) / Z(); }
  // <rho^2> = (e^{2 s^2} (s^2 + 4 s^4) - s^2) / (e^{2 s^2} - 1).
  double mean_rho2() const {
    const double s2 = s * s, e = std::exp(2 * s2);
    return (e * (s2 + 4 * s2 * s2) - s2) / (e - 1);
  }
};

// ---- the runs ----

struct Accum {
  double x2 = 0, p2 = 0;         // flat: <x^2>, <p^2>; ball: <rho^2>, <lambda^-2 |p|^2> / D
  double grad2 = 0, lap = 0;     // <|grad Phi|_g^2>, <Laplace-Beltrami Phi>
  std::vector<double> hist;      // ball: radius histogram (fractions)
  long samples = 0;
  long clamped = 0;              // ball: samples at the projection radius
  CWM_CODEC_FIELDS(x2, p2, grad2, lap, hist, samples, clamped)
};

// The seed of replica `replica` of cell (part, scheme, dt): keyed by the replica's index only,
// never by who computes it (thread or rank). Replicas below 256 keep the study's original
// stream numbers (so the committed results stand); a budget (--particle-steps) may ask for more,
// which draw from a second family of streams, one per cell, split by replica index.
std::uint64_t replica_seed(std::uint64_t base, int part, size_t scheme, size_t dt, int replica) {
  const std::uint64_t cell = (std::uint64_t(part) * 64 + scheme) * 16 + dt;
  if (replica < 256) return derive_seed(base, cell * 256 + std::uint64_t(replica));
  return derive_seed(derive_seed(base, ~cell), std::uint64_t(replica));
}

// The replicas a budget of `particle_steps` per cell buys at `per_replica` particle-steps each
// (at least two, for an interval).
int replicas_for_budget(long long particle_steps, long long per_replica) {
  const long long n = particle_steps / per_replica;
  if (n > 10'000'000) throw InputError("sampling: --particle-steps asks for more than 1e7 replicas per cell");
  return int(std::max(2LL, n));
}

StepParams params_for(const ComparedScheme& scheme, double h, double gamma, double T, Metric metric) {
  StepParams par;
  par.h = h;
  par.gamma = gamma;
  par.T_c = T;
  par.metric = metric;
  apply_variants(par, scheme.variants);
  return par;
}

// The study's own schemes: the flat part's presets, and on the ball also seed-geodesic.
std::vector<ComparedScheme> default_schemes(const std::vector<std::string>& names) {
  std::vector<ComparedScheme> v;
  for (const std::string& n : names) v.push_back({n, find_preset(preset_of(n))->scheme(), variants_of(n)});
  return v;
}

// The averages: common/flat_oscillator.hpp (shared with `cwm compare`).
Accum run_flat(const Config& cfg, const ComparedScheme& scheme, double h, std::uint64_t seed) {
  const StepParams par = params_for(scheme, h, cfg.gamma, cfg.kT, Metric::Flat);
  const FlatMoments m = flat_oscillator_moments(scheme.scheme, par, cfg.omega, cfg.kT, cfg.flat_batch,
                                                cfg.flat_burn, cfg.flat_steps, seed);
  Accum a;
  a.x2 = m.x2, a.p2 = m.p2, a.grad2 = m.grad2, a.lap = m.lap, a.samples = m.samples;
  return a;
}

Accum run_ball(const Config& cfg, const ComparedScheme& scheme, double h, std::uint64_t seed) {
  const StepParams par = params_for(scheme, h, cfg.ball_gamma, cfg.T, Metric::Poincare);
  Stepper<double> stepper(scheme.scheme, par);
  const HyperbolicWell<double> field(cfg.dim, cfg.kappa);
  PhiloxNoise<double> noise(seed);
  const int D = cfg.dim;
  Mat<double> z(cfg.ball_batch, D), p(cfg.ball_batch, D);
  noise.normal(z), noise.normal(p);
  // Start at geodesic radius ~ s in a random direction, momenta from N(0, T lambda^2).
  const double s = std::sqrt(cfg.T / cfg.kappa);
  for (Index b = 0; b < z.rows(); ++b) {
    z.row(b) *= std::tanh(s / 2) / z.row(b).norm();
    const double lam = 2 / (1 - z.row(b).squaredNorm());
    p.row(b) *= std::sqrt(cfg.T) * lam;
  }
  Accum a;
  a.hist.assign(cfg.bins, 0.0);
  integrate(stepper, z, p, field, noise, cfg.ball_burn + cfg.ball_steps, [&](const StepState<double>& st) {
    if (st.step <= cfg.ball_burn) return;
    for (Index b = 0; b < z.rows(); ++b) {
      const double r2 = z.row(b).squaredNorm(), r = std::sqrt(r2);
      const double rho = 2 * std::atanh(r), g = std::pow((1 - r2) / 2, 2);
      a.x2 += rho * rho;
      a.p2 += g * p.row(b).squaredNorm() / D;
      // |grad Phi|_g^2 = kappa^2 rho^2 (|grad rho|_g = 1); Laplace-Beltrami of 1/2 kappa rho^2 on
      // H^D is kappa (1 + (D - 1) rho coth rho) (-> kappa D at the origin).
      a.grad2 += cfg.kappa * cfg.kappa * rho * rho;
      a.lap += cfg.kappa * (1 + (D - 1) * (rho < 1e-8 ? 1.0 : rho / std::tanh(rho)));
      const int bin = int(r / cfg.r_hist_max * cfg.bins);
      if (bin < cfg.bins) a.hist[bin] += 1;
      if (r >= geom::kProjectRadius * (1 - 1e-12)) ++a.clamped;
      ++a.samples;
    }
  });
  const double n = double(a.samples);
  a.x2 /= n, a.p2 /= n, a.grad2 /= n, a.lap /= n;
  for (double& c : a.hist) c /= n;
  return a;
}

struct Stat {
  double mean = 0, se = 0;  // mean over replicas and its standard error
};
Stat stat(const std::vector<double>& v) {
  Stat s;
  for (double x : v) s.mean += x / double(v.size());
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.se = v.size() > 1 ? std::sqrt(ss / double(v.size() - 1) / double(v.size())) : std::nan("");
  return s;
}

std::string key_of(const std::string& scheme) {
  std::string k = scheme;
  // Presets keep their keys ("seed-geodesic" -> seed_geodesic); a user's scheme string becomes a
  // key of letters, digits and '_' ("B/2 A O A B/2" -> b_2_a_o_a_b_2).
  std::transform(k.begin(), k.end(), k.begin(), [](unsigned char c) { return std::isalnum(c) ? char(std::tolower(c)) : '_'; });
  return k;
}

}  // namespace

int main(int argc, char** argv) {
  const RankSession ranks(argc, argv);
  Config cfg;
  const ConfigTable table = cfg.table();
  long long particle_steps = 0;
  SchemeOptions selection;
  const StudyOptions opt = parse_cli(
      argc, argv, "sampling",
      "Configurational sampling error against dt for BAOAB, ABOBA, OBABO, BABO and seed: the flat harmonic "
      "oscillator against the closed forms and the discrete Lyapunov equation, and the Poincare ball with "
      "a hyperbolic harmonic well against its exact radial law; kinetic and configurational temperature",
      [&](CLI::App& app) {
        table.add_options(app);
        // Outside the config table: a run without it keeps its header (and bytes).
        app.add_option("--particle-steps", particle_steps,
                       "a budget of particle-steps per (scheme, dt) cell, split into independent replicas "
                       "(sets the replica count of each part; the intervals shrink as 1/sqrt(N))")
            ->check(CLI::Range(1LL, 1'000'000'000'000'000LL));
        // Also outside the table: --scheme replaces both parts' scheme lists (the header records them).
        add_scheme_options(app, selection);
      });
  return guarded("sampling", [&] {
    // The schemes of each part: the study's own, or exactly the user's (both parts).
    const std::vector<ComparedScheme> flat_set = selection.given() ? resolve_schemes(selection) : default_schemes(kSchemes);
    const std::vector<ComparedScheme> ball_set = selection.given() ? flat_set : default_schemes(kBallSchemes);
    std::vector<std::string> flat_names, ball_names;
    for (const ComparedScheme& c : flat_set) flat_names.push_back(c.label);
    for (const ComparedScheme& c : ball_set) ball_names.push_back(c.label);
    if (opt.quick) {
      cfg.flat_dts = {0.25, 1.0};
      cfg.ball_dts = {0.2, 0.4};
      cfg.flat_steps = 2000, cfg.flat_burn = 200, cfg.flat_batch = 32;
      cfg.ball_steps = 1000, cfg.ball_burn = 200, cfg.ball_batch = 8;
      cfg.replicas = 3;
    }
    if (std::find(cfg.ball_dts.begin(), cfg.ball_dts.end(), cfg.hist_dt) == cfg.ball_dts.end())
      cfg.hist_dt = cfg.ball_dts.back();

    // Part 1, exact: Lyapunov against the closed forms.
    struct Exact {
      double x2, p2, x2_closed, p2_closed;
    };
    std::map<std::pair<std::string, double>, Exact> exact;
    double closed_vs_lyapunov = 0;
    for (const ComparedScheme& c : flat_set)
      for (double h : cfg.flat_dts) {
        const Eigen::Matrix2d S = stationary_covariance(linear_step(c.scheme, h, cfg.omega, cfg.gamma, cfg.kT));
        const auto [cx, cp] = closed_form(c.label, h, cfg.omega, cfg.kT);
        exact[{c.label, h}] = {S(0, 0), S(1, 1), cx, cp};
        if (std::isfinite(cx))  // only presets have closed forms
          closed_vs_lyapunov = std::max({closed_vs_lyapunov, std::abs(S(0, 0) - cx) / cx, std::abs(S(1, 1) - cp) / cp});
      }
    if (!(closed_vs_lyapunov < 1e-10))
      throw std::runtime_error("the closed forms disagree with the Lyapunov solution by " + format_double(closed_vs_lyapunov));

    // Runs: (part, scheme, dt, replica), each on its own seed.
    struct Item {
      int part;
      size_t scheme, dt;
      int replica;
    };
    const long long flat_per_replica = (long long)cfg.flat_batch * cfg.flat_steps;
    const long long ball_per_replica = (long long)cfg.ball_batch * cfg.ball_steps;
    const int flat_replicas = particle_steps ? replicas_for_budget(particle_steps, flat_per_replica) : cfg.replicas;
    const int ball_replicas = particle_steps ? replicas_for_budget(particle_steps, ball_per_replica) : cfg.replicas;
    std::vector<Item> items;
    for (size_t s = 0; s < ball_set.size(); ++s)
      for (size_t d = 0; d < cfg.ball_dts.size(); ++d)
        for (int r = 0; r < ball_replicas; ++r) items.push_back({1, s, d, r});
    for (size_t s = 0; s < flat_set.size(); ++s)
      for (size_t d = 0; d < cfg.flat_dts.size(); ++d)
        for (int r = 0; r < flat_replicas; ++r) items.push_back({0, s, d, r});
    Progress progress("sampling", items.size());
    std::vector<Accum> acc(items.size());
    // The replicas are the items: spread over ranks, and over threads within each.
    distributed_for(
        items.size(), opt.threads,
        [&](size_t i) {
          const Item& it = items[i];
          const std::uint64_t seed = replica_seed(opt.seed, it.part, it.scheme, it.dt, it.replica);
          acc[i] = it.part == 0 ? run_flat(cfg, flat_set[it.scheme], cfg.flat_dts[it.dt], seed)
                                : run_ball(cfg, ball_set[it.scheme], cfg.ball_dts[it.dt], seed);
          progress.advance();
        },
        [&](size_t i) { return std::tie(acc[i]); });
    auto replicas_of = [&](int part, size_t s, size_t d) {
      std::vector<const Accum*> v;
      for (size_t i = 0; i < items.size(); ++i)
        if (items[i].part == part && items[i].scheme == s && items[i].dt == d) v.push_back(&acc[i]);
      return v;
    };

    OutputDir out(opt.out_dir);
    nlohmann::json config = table.json();
    if (particle_steps) config["particle_steps"] = particle_steps;
    if (selection.given()) config["schemes"] = config["ball_schemes"] = schemes_json(flat_set);
    const CsvHeader header = make_header(opt, config);
    Summary sum;

    // Part 1 tables.
    CsvWriter fr(out.path("flat_replicas.csv"), header, {"scheme", "dt", "replica", "x2", "p2", "T_kin", "T_conf"});
    CsvWriter fc(out.path("flat.csv"), header,
                 {"scheme", "dt", "x2", "x2_se", "p2", "p2_se", "x2_exact", "p2_exact", "x2_closed", "p2_closed",
                  "x2_continuous", "x2_rel_error", "x2_rel_error_se", "T_kin", "T_kin_se", "T_conf", "T_conf_se",
                  "x2_z_score", "p2_z_score", "x2_abs_rel_error"});
    double max_z = 0;
    std::map<std::pair<std::string, double>, Stat> flat_x2, flat_tkin, flat_tconf;
    for (size_t s = 0; s < flat_names.size(); ++s)
      for (size_t d = 0; d < cfg.flat_dts.size(); ++d) {
        const double h = cfg.flat_dts[d];
        std::vector<double> x2, p2, tk, tc;
        int r = 0;
        for (const Accum* a : replicas_of(0, s, d)) {
          x2.push_back(a->x2), p2.push_back(a->p2), tk.push_back(a->p2), tc.push_back(a->grad2 / a->lap);
          fr.row({flat_names[s], h, r++, a->x2, a->p2, a->p2, a->grad2 / a->lap});
        }
        const Stat sx = stat(x2), sp = stat(p2), sk = stat(tk), sc = stat(tc);
        const Exact& e = exact.at({flat_names[s], h});
        const double cont = cfg.kT / (cfg.omega * cfg.omega);
        const double zx = (sx.mean - e.x2) / sx.se, zp = (sp.mean - e.p2) / sp.se;
        max_z = std::max({max_z, std::abs(zx), std::abs(zp)});
        fc.row({flat_names[s], h, sx.mean, sx.se, sp.mean, sp.se, e.x2, e.p2, e.x2_closed, e.p2_closed, cont,
                sx.mean / cont - 1, sx.se / cont, sk.mean, sk.se, sc.mean, sc.se, zx, zp, std::abs(sx.mean / cont - 1)});
        flat_x2[{flat_names[s], h}] = sx, flat_tkin[{flat_names[s], h}] = sk, flat_tconf[{flat_names[s], h}] = sc;
      }
    fr.close();
    fc.close();

    // Part 2 tables.
    const RadialLaw law{std::sqrt(cfg.T / cfg.kappa)};
    const double rho2_exact = law.mean_rho2();
    std::vector<double> bin_exact(cfg.bins);
    for (int k = 0; k < cfg.bins; ++k) {
      const double lo = cfg.r_hist_max * k / cfg.bins, hi = cfg.r_hist_max * (k + 1) / cfg.bins;
      bin_exact[k] = law.cdf(2 * std::atanh(hi)) - law.cdf(2 * std::atanh(lo));
    }
    CsvWriter br(out.path("ball_replicas.csv"), header,
                 {"scheme", "dt", "replica", "rho2", "T_kin", "T_conf", "tv_distance", "clamped"});
    CsvWriter bc(out.path("ball.csv"), header,
                 {"scheme", "dt", "rho2", "rho2_se", "rho2_exact", "rho2_rel_error", "rho2_rel_error_se", "T_kin",
                  "T_kin_se", "T_conf", "T_conf_se", "T", "tv_distance", "tv_distance_se", "tv_pooled", "clamped"});
    CsvWriter bh(out.path("ball_histogram.csv"), header,
                 {"scheme", "dt", "bin", "r_lo", "r_hi", "r_mid", "density", "density_se", "density_exact"});
    std::map<std::pair<std::string, double>, Stat> ball_rho, ball_tkin, ball_tconf, ball_tv;
    std::map<std::pair<std::string, double>, double> ball_tv_pooled;
    for (size_t s = 0; s < ball_names.size(); ++s)
      for (size_t d = 0; d < cfg.ball_dts.size(); ++d) {
        const double h = cfg.ball_dts[d];
        std::vector<double> rho2, tk, tc, tv;
        std::vector<std::vector<double>> hists;
        long clamped = 0;
        int r = 0;
        for (const Accum* a : replicas_of(1, s, d)) {
          double t = 0;
          for (int k = 0; k < cfg.bins; ++k) t += 0.5 * std::abs(a->hist[k] - bin_exact[k]);
          rho2.push_back(a->x2), tk.push_back(a->p2), tc.push_back(a->grad2 / a->lap), tv.push_back(t);
          hists.push_back(a->hist);
          clamped += a->clamped;
          br.row({ball_names[s], h, r++, a->x2, a->p2, a->grad2 / a->lap, t, a->clamped});
        }
        // The pooled histogram's distance: its statistical floor is lower than one replica's.
        double pooled_tv = 0;
        for (int k = 0; k < cfg.bins; ++k) {
          std::vector<double> f;
          for (const auto& hh : hists) f.push_back(hh[k]);
          const Stat sf = stat(f);
          pooled_tv += 0.5 * std::abs(sf.mean - bin_exact[k]);
          const double lo = cfg.r_hist_max * k / cfg.bins, hi = cfg.r_hist_max * (k + 1) / cfg.bins, w = hi - lo;
          bh.row({ball_names[s], h, k, lo, hi, 0.5 * (lo + hi), sf.mean / w, sf.se / w, bin_exact[k] / w});
        }
        const Stat sr = stat(rho2), sk = stat(tk), sc = stat(tc), st = stat(tv);
        bc.row({ball_names[s], h, sr.mean, sr.se, rho2_exact, sr.mean / rho2_exact - 1, sr.se / rho2_exact, sk.mean, sk.se,
                sc.mean, sc.se, cfg.T, st.mean, st.se, pooled_tv, clamped});
        ball_rho[{ball_names[s], h}] = sr, ball_tkin[{ball_names[s], h}] = sk, ball_tconf[{ball_names[s], h}] = sc;
        ball_tv[{ball_names[s], h}] = st, ball_tv_pooled[{ball_names[s], h}] = pooled_tv;
      }
    br.close();
    bc.close();
    bh.close();
    {
      // The exact density in r on a fine grid, for the histogram figure.
      CsvWriter ed(out.path("ball_exact_density.csv"), header, {"r", "density_exact"});
      for (int i = 1; i < 400; ++i) {
        const double r = cfg.r_hist_max * i / 400.0, rho = 2 * std::atanh(r);
        ed.row({r, law.density(rho) * 2 / (1 - r * r)});
      }
      ed.close();
    }

    // The paper's table: flat oscillator at one dt, exact against sampled.
    {
      const double h = cfg.flat_dts[cfg.flat_dts.size() / 2];
      CsvHeader th = header;
      th.extra.emplace_back("digits", "4");
      CsvWriter t(out.path("table_flat.csv"), th,
                  {"scheme", "dt", "x2_closed_form", "x2_sampled", "x2_se", "p2_closed_form", "p2_sampled", "p2_se"});
      const CsvTable ft = CsvTable::read(out.path("flat.csv"));
      for (const std::string& s : flat_names) {
        const CsvTable r = ft.where("scheme", s).where("dt", format_double(h));
        t.row({s, h, r.numbers("x2_closed")[0], r.numbers("x2")[0], r.numbers("x2_se")[0], r.numbers("p2_closed")[0],
               r.numbers("p2")[0], r.numbers("p2_se")[0]});
      }
      t.close();
    }

    // Summary.
    sum.add("closed_form_vs_lyapunov", closed_vs_lyapunov,
            "largest relative difference between the closed forms and the Lyapunov solution", 2);
    sum.add("flat_max_z_score", max_z,
            "largest |sampled - exact discrete| / standard error of <x^2>, <p^2> over schemes and dt (flat)", 3);
    if (!particle_steps) {
      sum.add("replicas", cfg.replicas, "independent replicas per scheme and dt");
    } else {
      sum.add("particle_steps", double(particle_steps), "budget of particle-steps per scheme and dt", 3);
      sum.add("flat_replicas", flat_replicas, "independent replicas per scheme and dt (flat, from the budget)");
      sum.add("ball_replicas", ball_replicas, "independent replicas per scheme and dt (ball, from the budget)");
      // Per cell: the budget spent and the 95 % interval of the headline average.
      CsvWriter bw(out.path("budget.csv"), header,
                   {"part", "scheme", "dt", "replicas", "particle_steps", "mean", "ci95_half_width"});
      for (int part : {0, 1}) {
        const auto& names = part == 0 ? flat_names : ball_names;
        const auto& dts = part == 0 ? cfg.flat_dts : cfg.ball_dts;
        for (size_t s = 0; s < names.size(); ++s)
          for (size_t d = 0; d < dts.size(); ++d) {
            std::vector<double> v;
            for (const Accum* a : replicas_of(part, s, d)) v.push_back(a->x2);
            const MeanInterval ci = replica_interval(v, 0.95);
            const long long per = part == 0 ? flat_per_replica : ball_per_replica;
            bw.row({part == 0 ? "flat_x2" : "ball_rho2", names[s], dts[d], v.size(),
                    double(per) * double(v.size()), ci.mean, ci.hi - ci.mean});
          }
      }
      bw.close();
    }
    sum.add("omega", cfg.omega, "flat oscillator frequency", 3);
    sum.add("kt", cfg.kT, "flat oscillator temperature kT", 3);
    sum.add("gamma", cfg.gamma, "flat oscillator friction", 3);
    sum.add("flat_batch", cfg.flat_batch, "particles per flat replica");
    sum.add("flat_steps", cfg.flat_steps, "steps per flat replica after burn-in");
    sum.add("flat_burn", cfg.flat_burn, "burn-in steps per flat replica");
    sum.add("flat_dt_min", cfg.flat_dts.front(), "smallest dt of the flat sweep", 3);
    sum.add("ball_dim", cfg.dim, "dimension of the ball runs");
    sum.add("ball_gamma", cfg.ball_gamma, "friction of the ball runs", 3);
    sum.add("ball_batch", cfg.ball_batch, "particles per ball replica");
    sum.add("ball_steps", cfg.ball_steps, "steps per ball replica after burn-in");
    sum.add("ball_burn", cfg.ball_burn, "burn-in steps per ball replica");
    sum.add("ball_dt_min", cfg.ball_dts.front(), "smallest dt of the ball sweep", 3);
    sum.add("bins", cfg.bins, "radius histogram bins");
    sum.add("r_hist_max", cfg.r_hist_max, "upper end of the radius histogram", 3);
    const double hf = cfg.flat_dts.back();
    sum.add("flat_dt_max", hf, "largest dt of the flat sweep", 3);
    const double hm = cfg.flat_dts[cfg.flat_dts.size() / 2];
    sum.add("flat_dt_mid", hm, "dt of the flat table", 3);
    for (const std::string& s : flat_names) {
      const std::string k = key_of(s);
      sum.add("flat_" + k + "_x2_rel_error_max", flat_x2.at({s, hf}).mean * cfg.omega * cfg.omega / cfg.kT - 1,
              s + ": relative error of sampled <x^2> at the largest flat dt", 3);
      sum.add("flat_" + k + "_x2_rel_error_se", flat_x2.at({s, hf}).se * cfg.omega * cfg.omega / cfg.kT,
              s + ": its standard error", 2);
      sum.add("flat_" + k + "_tkin_max", flat_tkin.at({s, hf}).mean, s + ": kinetic temperature at the largest flat dt", 3);
      sum.add("flat_" + k + "_tconf_max", flat_tconf.at({s, hf}).mean,
              s + ": configurational temperature at the largest flat dt", 3);
      const Exact& e = exact.at({s, hf});
      sum.add("flat_" + k + "_x2_exact_max", e.x2, s + ": exact discrete <x^2> at the largest flat dt", 4);
      sum.add("flat_" + k + "_p2_exact_max", e.p2, s + ": exact discrete <p^2> at the largest flat dt", 4);
    }
    sum.add("ball_temperature", cfg.T, "temperature of the ball runs", 3);
    sum.add("ball_kappa", cfg.kappa, "stiffness of the hyperbolic well", 3);
    sum.add("ball_rho2_exact", rho2_exact, "exact <rho^2> of the hyperbolic well", 4);
    sum.add("ball_rho2_exact_force15", RadialLaw{std::sqrt(cfg.T / (1.5 * cfg.kappa))}.mean_rho2(),
            "exact <rho^2> of the well with force x 1.5 (kappa x 1.5), the law the seed step's kicks aim at", 4);
    const double hb = cfg.ball_dts.back();
    sum.add("ball_dt_max", hb, "largest dt of the ball sweep", 3);
    sum.add("hist_dt", cfg.hist_dt, "dt of the histogram figure", 3);
    {
      // The smallest ball dt at which a scheme's samples reach the projection radius (NaN: none).
      const CsvTable bt = CsvTable::read(out.path("ball.csv"));
      for (const std::string& s : ball_names) {
        double first = std::nan("");
        const CsvTable r = bt.where("scheme", s);
        const std::vector<double> dts = r.numbers("dt"), cl = r.numbers("clamped");
        for (size_t i = 0; i < dts.size(); ++i)
          if (cl[i] > 0 && std::isnan(first)) first = dts[i];
        sum.add("ball_" + key_of(s) + "_clamp_dt", first,
                s + ": smallest dt with samples at the projection radius 0.99 (NaN: none)", 3);
      }
    }
    for (const std::string& s : ball_names) {
      const std::string k = key_of(s);
      sum.add("ball_" + k + "_rho2_rel_error_max", ball_rho.at({s, hb}).mean / rho2_exact - 1,
              s + ": relative error of <rho^2> at the largest ball dt", 3);
      sum.add("ball_" + k + "_rho2_rel_error_se", ball_rho.at({s, hb}).se / rho2_exact, s + ": its standard error", 2);
      sum.add("ball_" + k + "_rho2_rel_error_min_dt", ball_rho.at({s, cfg.ball_dts.front()}).mean / rho2_exact - 1,
              s + ": relative error of <rho^2> at the smallest ball dt", 3);
      sum.add("ball_" + k + "_tkin_max", ball_tkin.at({s, hb}).mean, s + ": kinetic temperature at the largest ball dt", 3);
      sum.add("ball_" + k + "_tconf_max", ball_tconf.at({s, hb}).mean,
              s + ": configurational temperature at the largest ball dt", 3);
      sum.add("ball_" + k + "_tv_hist", ball_tv_pooled.at({s, cfg.hist_dt}),
              s + ": total-variation distance of the pooled radius histogram from the exact law at hist_dt", 2);
      sum.add("ball_" + k + "_tv_replica", ball_tv.at({s, cfg.hist_dt}).mean,
              s + ": mean total-variation distance of one replica's histogram at hist_dt", 2);
    }
    sum.write(out, header);

    // Figures.
    const fs::path f_csv = out.path("flat.csv"), b_csv = out.path("ball.csv");
    {
      Figure f;
      f.title = "flat harmonic oscillator: configurational error of <x^2> (points: sampled +- s.e.; lines: exact discrete)";
      f.x = {"time step dt", "time units", false, {}, {}};
      f.y = {"<x^2> omega^2 / kT - 1", "dimensionless", false, {}, {}};
      for (const std::string& s : flat_names)
        f.series.push_back({f_csv, "dt", "x2_rel_error", {{"scheme", s}}, "x2_rel_error_se", s + " sampled", Style::points});
      // Exact discrete values as lines: relative error of x2_exact.
      CsvWriter ex(out.path("flat_exact.csv"), header,
                   {"scheme", "dt", "x2_rel_error_exact", "p2_exact", "x2_abs_rel_error_exact"});
      std::set<std::string> exact_zero;  // schemes whose exact discrete <x^2> error is zero (rounding) everywhere
      for (const ComparedScheme& c : flat_set) {
        const std::string& s = c.label;
        double largest = 0;
        for (int i = 1; i <= 60; ++i) {  // h = 0 is the identity map: no stationary law
          const double h = cfg.flat_dts.back() * i / 60.0;
          const Eigen::Matrix2d S = stationary_covariance(linear_step(c.scheme, h, cfg.omega, cfg.gamma, cfg.kT));
          largest = std::max(largest, std::abs(S(0, 0) * cfg.omega * cfg.omega / cfg.kT - 1));
          ex.row({s, h, S(0, 0) * cfg.omega * cfg.omega / cfg.kT - 1, S(1, 1),
                  std::abs(S(0, 0) * cfg.omega * cfg.omega / cfg.kT - 1)});
        }
        if (largest < 1e-12) exact_zero.insert(s);
      }
      ex.close();
      const fs::path e_csv = out.path("flat_exact.csv");
      for (const std::string& s : flat_names)
        f.series.push_back({e_csv, "dt", "x2_rel_error_exact", {{"scheme", s}}, "", s + " exact", Style::lines});
      f.key = "outside right top";
      render(f, out.path("flat_x2"));
      // The same errors on a log scale: on the linear axis the second-order schemes' errors, three
      // orders below the seed step's, lie on the zero line. Exact zeros (BAOAB's and ABOBA's
      // exact configurational sampling: below 1e-12 at every dt) have no place on it and are left out.
      Figure g = f;
      g.title = "flat harmonic oscillator: |<x^2> omega^2 / kT - 1| (points: sampled; lines: exact discrete)";
      g.y = {"|<x^2> omega^2 / kT - 1|", "dimensionless", true, {}, {}};
      g.series.clear();
      for (const std::string& s : flat_names)
        g.series.push_back({f_csv, "dt", "x2_abs_rel_error", {{"scheme", s}}, "", s + " sampled", Style::points});
      for (const std::string& s : flat_names)
        if (!exact_zero.count(s))
          g.series.push_back({e_csv, "dt", "x2_abs_rel_error_exact", {{"scheme", s}}, "", s + " exact", Style::lines});
      render(g, out.path("flat_x2_log"));

      for (const auto& [col, what] : {std::pair<std::string, std::string>{"T_kin", "kinetic temperature <p^2>"},
                                      {"T_conf", "configurational temperature <|grad Phi|^2> / <Laplacian Phi>"}}) {
        Figure t;
        t.title = "flat harmonic oscillator: " + what + " (+- s.e. over replicas)";
        t.x = {"time step dt", "time units", false, {}, {}};
        t.y = {col, "units of kT", false, {}, {}};
        for (const std::string& s : flat_names)
          t.series.push_back({f_csv, "dt", col, {{"scheme", s}}, col + "_se", s, Style::linespoints});
        t.key = "outside right top";
        render(t, out.path("flat_" + col));
      }
    }
    {
      Figure f;
      f.title = "Poincare ball, hyperbolic well: relative error of <rho^2> (+- s.e. over replicas)";
      f.x = {"time step dt", "time units", false, {}, {}};
      // Clipped to [-1, 1]: the seed step's unstable large-dt runs would otherwise flatten every other curve.
      f.y = {"<rho^2> / <rho^2>_exact - 1 (clipped to [-1, 1])", "dimensionless", false, -1.0, 1.0};
      for (const std::string& s : ball_names)
        f.series.push_back({b_csv, "dt", "rho2_rel_error", {{"scheme", s}}, "rho2_rel_error_se", s, Style::linespoints});
      f.key = "outside right top";
      render(f, out.path("ball_rho2"));

      for (const auto& [col, what] :
           {std::pair<std::string, std::string>{"T_kin", "kinetic temperature <lambda^-2 |p|^2> / D"},
            {"T_conf", "configurational temperature <|grad Phi|_g^2> / <Delta_g Phi>"}}) {
        Figure t;
        t.title = "Poincare ball: " + what + " (+- s.e. over replicas)";
        t.x = {"time step dt", "time units", false, {}, {}};
        t.y = {col + " (clipped to [0, 2 T_c])", "units of T_c", false, 0.0, 2 * cfg.T};
        for (const std::string& s : ball_names)
          t.series.push_back({b_csv, "dt", col, {{"scheme", s}}, col + "_se", s, Style::linespoints});
        t.series.push_back({b_csv, "dt", "T", {{"scheme", "BAOAB"}}, "", "T_c (exact)", Style::lines});
        t.key = "outside right top";
        render(t, out.path("ball_" + col));
      }

      Figure h;
      char dt_text[32];
      std::snprintf(dt_text, sizeof dt_text, "%g", cfg.hist_dt);  // a title, not data: %.17g would print 0.40000000000000002
      h.title = std::string("Poincare ball: radius histogram at dt = ") + dt_text + " against the exact marginal";
      h.x = {"Euclidean radius r = |z|", "dimensionless", false, {}, {}};
      h.y = {"probability density of r", "1 / radius", false, {}, {}};
      const fs::path h_csv = out.path("ball_histogram.csv");
      for (const std::string& s : ball_names)
        h.series.push_back({h_csv, "r_mid", "density", {{"scheme", s}, {"dt", format_double(cfg.hist_dt)}}, "density_se", s,
                            Style::points});
      h.series.push_back({out.path("ball_exact_density.csv"), "r", "density_exact", {}, "", "exact", Style::lines});
      h.key = "top left";
      render(h, out.path("radial_density"));

      Figure tv;
      tv.title = "Poincare ball: total-variation distance of the pooled radius histogram from the exact law";
      tv.x = {"time step dt", "time units", false, {}, {}};
      tv.y = {"TV distance", "dimensionless", true, {}, {}};
      for (const std::string& s : ball_names)
        tv.series.push_back({b_csv, "dt", "tv_pooled", {{"scheme", s}}, "", s, Style::linespoints});
      tv.key = "outside right top";
      render(tv, out.path("ball_tv"));
    }
    for (const auto& name : out.commit()) std::cout << (opt.out_dir / name).string() << '\n';
  });
}
