// cfl: where the design's three squashing bounds keep the world model's integration on the ball
// and where they do not (REFERENCE.md 4, design section 5).
//
// All three bounds come from one length l = min_length: the force kick is squashed below
// F_max = 2 gamma l / h, the drift velocity below V_alg = l / h, and the thermostat's conformal
// factor capped at cf_max = max(2 l / (c2 sqrt(D) h), 2). The design's claim is that they prevent
// numerical blow-up near the boundary; the reference also projects every drift onto |z| <= 0.99.
//
// Over a grid of step h, l and start radius r0 (up to 0.99), with each of the 2^3 subsets of the
// bounds switched on, trajectories of every listed world model (results/model/models.json, --models;
// rows carry a `model` column, the default model keeps its summary keys and figures, the others'
// end in their name: common/model_outputs.hpp) (fixed chart weights and action per
// trajectory, the model's own momentum initialisation, the thermostat at the model's T_c, the
// reference step) are integrated for a fixed number of steps, and each trajectory is classified:
//   blow-up          a non-finite z or p at any sub-step
//   left the ball    a drift lands at |z| >= 1 before the projection
//   at the boundary  a drift lands within 1e-6 of the boundary (where tanh in the exp map and the
//                    reference's clamps saturate)
//   clamped          a drift lands at |z| > 0.99, so the projection moves it
// together with the largest Euclidean and hyperbolic displacement of one step relative to l
// (V_alg = l / h is meant to bound the displacement per step by l).
//
// The library's Stepper runs the step; an observer of its sub-steps (integrators/schemes/step_observer.hpp)
// recomputes the position each drift reaches before the projection, and classifies it.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>

#include "common/config_table.hpp"
#include "common/csv.hpp"
#include "common/model_outputs.hpp"
#include "common/figure.hpp"
#include "common/output_dir.hpp"
#include "common/distributed_for.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "common/provenance.hpp"
#include "common/study_cli.hpp"
#include "common/summary.hpp"
#include "common/uncertainty.hpp"
#include "integrators/schemes/integrate.hpp"
#include "random/noise.hpp"
#include "integrators/substeps/squash.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"

namespace {

using namespace cwm;
using namespace cwm::study;
namespace fs = std::filesystem;

// Which of the three bounds are on: bit 0 F_max, bit 1 V_alg, bit 2 cf_max.
struct Bounds {
  bool F = false, V = false, C = false;
  static Bounds of(int mask) { return {bool(mask & 1), bool(mask & 2), bool(mask & 4)}; }
  std::string name() const {
    if (F && V && C) return "all";
    if (!F && !V && !C) return "none";
    std::string s;
    for (auto [on, n] : {std::pair{F, "F"}, std::pair{V, "V"}, std::pair{C, "cf"}})
      if (on) s += (s.empty() ? "" : "+") + std::string(n);
    return s;
  }
};
// Documentation order: the design (all), each one left out, each one alone, none.
const std::vector<int> kMasks = {7, 6, 5, 3, 1, 2, 4, 0};

struct Config {
  std::vector<double> dts = {0.003, 0.01, 0.03, 0.1, 0.3, 1.0};
  std::vector<double> lengths = {0.01, 0.03, 0.1};
  std::vector<double> radii = {0.0, 0.5, 0.9, 0.95, 0.98, 0.99};
  double probe_interior = 0.5, probe_near = 0.95;  // start radii of the figures over h
  int batch = 64;
  int steps = 200;
  std::string models;  // default: every model of results/model/models.json

  ConfigTable table() {
    return ConfigTable()
        .value("dts", dts)
        .value("lengths", lengths)
        .value("radii", radii)
        .value("probe_interior", probe_interior)
        .value("probe_near", probe_near)
        .option("batch", batch, "trajectories per grid cell", CLI::PositiveNumber)
        .option("steps", steps, "steps per trajectory", CLI::PositiveNumber)
        .models("models", models);
  }
};

struct GridCell {
  double h, l, r0;
  int mask;
};

struct TrajectoryStats {
  bool blew_up = false, left = false, boundary = false, clamped = false;
  int clamp_events = 0;
  double max_radius = 0;        // before projection, over finite drifts
  double max_step_euclid = 0;   // max |z_{n+1} - z_n| over steps
  double max_step_hyp = 0;      // max hyperbolic distance d(z_n, z_{n+1})
  double max_kick_ratio = 0;    // max |force - control| / F_max (before squashing; F_max of l, h)
  double max_speed_ratio = 0;   // max |w| / V_alg (before squashing)
};

// Observes the reference step's sub-steps. Before a drift, the position it will reach before the
// projection is recomputed with the reference's batch geometry (REFERENCE.md 4 step 3:
// v = lambda^-2 p, w = v - (tau/2) Gamma(z)[v, v], squashed by V_alg, exp_z(tau w)); after it, that
// position is classified. `recompute_diff` collects max |project(recomputed) - library| (rounding),
// the check that the recomputation is the library's drift. Every kick records the raw force ratio
// of the evaluation it applies.
class CflRecorder {
 public:
  CflRecorder(std::vector<TrajectoryStats>& st, double F_ref, double V_ref) : st_(st), F_ref_(F_ref), V_ref_(V_ref) {}
  double recompute_diff = 0;

  void before(const SubStepEvent<double>& e) {
    if (e.letter() != 'A') return;
    const Mat<double>& z = e.z();
    const Mat<double> v = geom::scale_rows(geom::lambda_inv_sq(z), e.p());
    Mat<double> w = v - (e.tau / 2.0) * geom::christoffel(z, v);
    for (Index b = 0; b < z.rows(); ++b) st_[b].max_speed_ratio = std::max(st_[b].max_speed_ratio, w.row(b).norm() / V_ref_);
    if (e.c.params().V_alg > 0) squash_rows(w, e.c.params().V_alg);
    z_pre_ = geom::exp_map(z, Mat<double>(e.tau * w));
  }
  void after(const SubStepEvent<double>& e) {
    if (e.letter() == 'B') {
      const FieldValues<double>& f = e.values();  // the kick's own (cached) evaluation
      const Vec<double> raw = geom::norms(Mat<double>(f.force - f.control));
      for (Index b = 0; b < raw.size(); ++b) st_[b].max_kick_ratio = std::max(st_[b].max_kick_ratio, raw(b) / F_ref_);
    }
    if (e.letter() != 'A') return;
    const Mat<double>& z = e.z();
    const Mat<double> z_proj = geom::project_to_ball(z_pre_);
    for (Index b = 0; b < z.rows(); ++b) {
      const double r = z_pre_.row(b).norm();
      if (!std::isfinite(r) || !z.row(b).allFinite()) continue;
      recompute_diff = std::max(recompute_diff, (z_proj.row(b) - z.row(b)).cwiseAbs().maxCoeff());
      TrajectoryStats& s = st_[b];
      s.max_radius = std::max(s.max_radius, r);
      s.left = s.left || r >= 1.0;
      s.boundary = s.boundary || r >= 1.0 - 1e-6;
      if (geom::projection_clamps(z_pre_, b)) s.clamped = true, ++s.clamp_events;
    }
  }

 private:
  std::vector<TrajectoryStats>& st_;
  double F_ref_, V_ref_;
  Mat<double> z_pre_;
};

struct Integration {
  std::vector<TrajectoryStats> stats;
  double recompute_diff = 0;  // see CflRecorder
};

// `steps` reference steps (B/2 R B/2 A/2 O A/2 B/2) from (z0, p0) at fixed rw and action.
Integration integrate_cell(const WorldModel<double>& m, const Mat<double>& z0, const Mat<double>& p0,
                           const Mat<double>& rw, const Mat<double>& a, const StepParams& par, double F_ref,
                           double V_ref, int steps, std::uint64_t seed) {
  const Index B = z0.rows();
  WorldModelField<double> field(m);
  field.set_context(rw, a);
  PhiloxNoise<double> noise(seed);
  Integration r{std::vector<TrajectoryStats>(B)};
  CflRecorder recorder(r.stats, F_ref, V_ref);
  Stepper<double> stepper(seed_scheme(), par);
  Mat<double> z = z0, p = p0, z_prev = z0;
  integrate(stepper, z, p, field, noise, steps, [&](const StepState<double>&) {
    const Vec<double> hyp = geom::distance(z_prev, z);
    for (Index b = 0; b < B; ++b) {
      TrajectoryStats& s = r.stats[b];
      if (!z.row(b).allFinite() || !p.row(b).allFinite()) {
        s.blew_up = true;
        continue;
      }
      s.max_step_euclid = std::max(s.max_step_euclid, (z.row(b) - z_prev.row(b)).norm());
      s.max_step_hyp = std::max(s.max_step_hyp, hyp(b));
    }
    z_prev = z;
  }, Phi::Evaluate, recorder);
  r.recompute_diff = recorder.recompute_diff;
  return r;
}

struct Starts {
  Mat<double> z0, p0, a, rw;
};

// B starts at radius exactly r0 (directions uniform on the sphere), the model's momentum
// initialisation, standard normal actions and uniform chart weights. The directions and actions
// depend only on the seed, so every cell sees the same directions.
Starts make_starts(const WorldModel<double>& m, Index B, double r0, std::uint64_t seed) {
  const ModelConfig& c = m.config();
  PhiloxNoise<double> noise(seed);
  Starts s{Mat<double>(B, c.latent_dim), {}, Mat<double>(B, c.action_width()),
           Mat<double>::Constant(B, c.num_charts, 1.0 / c.num_charts)};
  noise.normal(s.z0), noise.normal(s.a);
  for (Index b = 0; b < B; ++b) s.z0.row(b) *= r0 / std::max(s.z0.row(b).norm(), 1e-12);
  s.p0 = m.momentum_init(s.z0);
  return s;
}

// A grid value for titles, legends and descriptions ("0.99", not "0.98999999999999999").
std::string short_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

StepParams cell_params(const ModelConfig& c, const GridCell& cell) {
  const Bounds on = Bounds::of(cell.mask);
  const CflBounds cfl = cfl_bounds(cell.l, cell.h, c.gamma_friction, c.T_c, c.latent_dim);
  StepParams p;
  p.h = cell.h;
  p.gamma = c.gamma_friction;
  p.T_c = c.T_c;
  p.beta_curl = c.beta_curl;
  p.rotation_on = c.use_boris;
  p.F_max = on.F ? cfl.F_max : 0.0;
  p.V_alg = on.V ? cfl.V_alg : 0.0;
  p.cf_max = on.C ? cfl.cf_max : 0.0;
  return p;
}

struct CellResult {
  double recompute_diff = 0;
  double blow_up = 0, left = 0, boundary = 0, clamped = 0, clamp_events = 0;
  double max_radius = 0, max_step_euclid = 0, max_step_hyp = 0, max_kick_ratio = 0, max_speed_ratio = 0;
};

CellResult summarise(const std::vector<TrajectoryStats>& st) {
  CellResult r;
  const double B = double(st.size());
  for (const auto& s : st) {
    r.blow_up += s.blew_up / B, r.left += s.left / B, r.boundary += s.boundary / B, r.clamped += s.clamped / B;
    r.clamp_events += s.clamp_events / B;
    r.max_radius = std::max(r.max_radius, s.max_radius);
    r.max_step_euclid = std::max(r.max_step_euclid, s.max_step_euclid);
    r.max_step_hyp = std::max(r.max_step_hyp, s.max_step_hyp);
    r.max_kick_ratio = std::max(r.max_kick_ratio, s.max_kick_ratio);
    r.max_speed_ratio = std::max(r.max_speed_ratio, s.max_speed_ratio);
  }
  return r;
}


}  // namespace

int main(int argc, char** argv) {
  const RankSession ranks(argc, argv);
  Config cfg;
  const ConfigTable table = cfg.table();
  const StudyOptions opt = parse_cli(
      argc, argv, "cfl",
      "Fraction of each world model's trajectories that blow up, leave the ball or hit the projection clamp "
      "over a grid of step, min_length and start radius, with and without each CFL squashing bound",
      [&](CLI::App& app) { table.add_options(app); });
  return guarded("cfl", [&] {
    if (opt.quick) {
      cfg.dts = {0.01, 0.3};
      cfg.lengths = {0.03};
      cfg.radii = {0.5, 0.95, 0.99};
      cfg.batch = 4;
      cfg.steps = 10;
    }
    for (double r : {cfg.probe_interior, cfg.probe_near})
      if (std::find(cfg.radii.begin(), cfg.radii.end(), r) == cfg.radii.end())
        throw InputError("cfl: the probe radius " + short_text(r) + " is not on the grid of start radii");
    const std::vector<StudyModel> models = select_models(cfg.models);
    std::vector<WorldModel<double>> wms;
    for (const StudyModel& m : models) wms.push_back(load_world_model(m.weights.string()));
    const size_t nmod = models.size();
    OutputDir out(opt.out_dir);
    nlohmann::json config = table.json();
    config["models"] = models_config(models);
    const CsvHeader header = make_header(opt, config);

    std::vector<GridCell> cells;
    for (double h : cfg.dts)
      for (double l : cfg.lengths)
        for (double r0 : cfg.radii)
          for (int mask : kMasks) cells.push_back({h, l, r0, mask});
    const size_t nc = cells.size();
    Progress progress("cfl", nmod * nc);

    // Starts per model and radius (shared by every h, l and bound subset); the thermostat's draws
    // per cell index, so that subsets of one (h, l, r0) see the same noise, and every model the
    // same directions, actions and draws.
    std::vector<std::map<double, Starts>> starts(nmod);
    for (size_t k = 0; k < nmod; ++k)
      for (size_t i = 0; i < cfg.radii.size(); ++i)
        starts[k].emplace(cfg.radii[i], make_starts(wms[k], cfg.batch, cfg.radii[i], derive_seed(opt.seed, 0)));
    const std::uint64_t noise_base = derive_seed(opt.seed, 1);

    std::vector<std::vector<CellResult>> all_results(nmod, std::vector<CellResult>(nc));  // [model][cell]
    distributed_for(nmod * nc, opt.threads, [&](size_t j) {
      const size_t k = j / nc, i = j % nc;
      const ModelConfig& mc = wms[k].config();
      const GridCell& c = cells[i];
      const CflBounds cfl = cfl_bounds(c.l, c.h, mc.gamma_friction, mc.T_c, mc.latent_dim);
      const Starts& s = starts[k].at(c.r0);
      // The noise seed depends on (h, l, r0) only, not on the subset of bounds.
      const size_t base_cell = i - i % kMasks.size();
      const Integration r = integrate_cell(wms[k], s.z0, s.p0, s.rw, s.a, cell_params(mc, c), cfl.F_max, cfl.V_alg,
                                           cfg.steps, derive_seed(noise_base, base_cell));
      all_results[k][i] = summarise(r.stats);
      all_results[k][i].recompute_diff = r.recompute_diff;
      progress.advance();
    }, [&](size_t j) { return std::tie(all_results[j / nc][j % nc]); });
    for (const auto& results : all_results)
      for (const CellResult& r : results)
        if (!(r.recompute_diff < 1e-9))
          throw std::runtime_error("the recomputed drift differs from the library's by " + format_double(r.recompute_diff) +
                                   ": the clamp classification would not describe the library's step");

    // A fraction of the batch's trajectories with its 95 % Wilson interval: the fractions are
    // sums of 1 / batch, so the count is exact after rounding.
    auto wilson_of = [&](double fraction) {
      return wilson_interval(std::lround(fraction * double(cfg.batch)), long(cfg.batch));
    };
    CsvWriter w(out.path("cells.csv"), header,
                {"model", "h", "min_length", "r0", "bounds", "F_on", "V_on", "cf_on", "F_max", "V_alg", "cf_max", "frac_blow_up",
                 "frac_left_ball", "frac_boundary", "frac_clamped", "clamp_events", "max_radius", "boundary_gap",
                 "max_step_over_l", "max_hyp_step_over_l", "max_kick_over_F_max", "max_speed_over_V_alg",
                 "trajectories", "steps", "frac_blow_up_lo", "frac_blow_up_hi", "frac_left_ball_lo",
                 "frac_left_ball_hi", "frac_boundary_lo", "frac_boundary_hi", "frac_clamped_lo", "frac_clamped_hi"});
    for (size_t k = 0; k < nmod; ++k)
      for (size_t i = 0; i < nc; ++i) {
        const ModelConfig& mc = wms[k].config();
        const GridCell& c = cells[i];
        const Bounds on = Bounds::of(c.mask);
        const CflBounds cfl = cfl_bounds(c.l, c.h, mc.gamma_friction, mc.T_c, mc.latent_dim);
        const CellResult& r = all_results[k][i];
        w.row({models[k].name, c.h, c.l, c.r0, on.name(), on.F, on.V, on.C, cfl.F_max, cfl.V_alg, cfl.cf_max, r.blow_up, r.left, r.boundary,
               r.clamped, r.clamp_events, r.max_radius, 1.0 - r.max_radius, r.max_step_euclid / c.l, r.max_step_hyp / c.l, r.max_kick_ratio,
               r.max_speed_ratio, cfg.batch, cfg.steps, wilson_of(r.blow_up).lo, wilson_of(r.blow_up).hi,
               wilson_of(r.left).lo, wilson_of(r.left).hi, wilson_of(r.boundary).lo, wilson_of(r.boundary).hi,
               wilson_of(r.clamped).lo, wilson_of(r.clamped).hi});
      }
    w.close();

    // ---- summary: the grid once, then each model's numbers (model_outputs.hpp) ----
    Summary summary;
    summary.add("cells", cells.size(), "grid cells (h x min_length x r0 x bound subsets)");
    summary.add("trajectories_per_cell", cfg.batch, "trajectories per cell");
    summary.add("steps", cfg.steps, "steps per trajectory");
    summary.add("h_min", cfg.dts.front(), "smallest step h of the grid");
    summary.add("h_max", cfg.dts.back(), "largest step h of the grid");
    summary.add("r_max", cfg.radii.back(), "largest start radius of the grid");
    summary.add("probe_h", cfg.dts.back(), "the large step of the clamp probes");
    summary.add("probe_r_interior", cfg.probe_interior, "the interior start radius of the clamp probes");
    summary.add("probe_r_near", cfg.probe_near, "the near-boundary start radius of the clamped_near_* probes");
    summary.add("models", nmod, "world models the study ran on");
    const fs::path csv = out.path("cells.csv");
    for (size_t k = 0; k < nmod; ++k) {
      const ModelConfig& mc = wms[k].config();
      const std::vector<CellResult>& results = all_results[k];
      ModelSummary sum(summary, models[k]);
      auto find = [&](double h, double l, double r0, int mask) -> const CellResult* {
        for (size_t i = 0; i < cells.size(); ++i)
          if (cells[i].h == h && cells[i].l == l && cells[i].r0 == r0 && cells[i].mask == mask) return &results[i];
        return nullptr;
      };
      // The largest value of `f` over the cells with bound subset `mask` (every subset for -1).
      auto worst = [&](int mask, auto f) {
        double m = -std::numeric_limits<double>::infinity();
        for (size_t i = 0; i < cells.size(); ++i)
          if (mask < 0 || cells[i].mask == mask) m = std::max(m, f(cells[i], results[i]));
        return m;
      };
      sum.add("model_dt", mc.dt, "the model's step h");
      sum.add("model_min_length", mc.min_length, "the model's min_length");
      // The worst cell's fraction, and the upper end of its 95 % Wilson interval: 0 of 64
      // trajectories bounds the cell's probability only by 0.057, not by 0.
      auto add_worst = [&](const std::string& key, double fraction, const std::string& what) {
        sum.add(key, fraction, what);
        sum.add(key + "_hi", wilson_of(fraction).hi, "95 % Wilson upper end of " + key + " (one cell's batch)", 2);
      };
      add_worst("blow_up_max", worst(-1, [](const GridCell&, const CellResult& r) { return r.blow_up; }),
                "largest fraction of blown-up trajectories in any cell, any subset of bounds");
      add_worst("left_ball_max", worst(-1, [](const GridCell&, const CellResult& r) { return r.left; }),
                "largest fraction of trajectories whose drift lands at |z| >= 1, any cell and subset");
      add_worst("boundary_max", worst(-1, [](const GridCell&, const CellResult& r) { return r.boundary; }),
                "largest fraction of trajectories reaching within 1e-6 of the boundary, any cell and subset");
      auto gap = [](const GridCell&, const CellResult& r) { return -(1.0 - r.max_radius); };
      sum.add("boundary_gap_min", -worst(-1, gap), "smallest 1 - |z| of any drift before the projection, any cell and subset");
      double gap_v_on = 1, gap_v_off = 1;
      for (size_t i = 0; i < cells.size(); ++i) {
        double& g = Bounds::of(cells[i].mask).V ? gap_v_on : gap_v_off;
        g = std::min(g, 1.0 - results[i].max_radius);
      }
      sum.add("boundary_gap_min_v_on", gap_v_on, "smallest 1 - |z| before the projection over the subsets with V_alg on");
      sum.add("boundary_gap_min_v_off", gap_v_off, "smallest 1 - |z| before the projection over the subsets with V_alg off");
      for (int mask : {7, 0}) {
        const std::string b = Bounds::of(mask).name();
        sum.add("step_over_l_max_" + b, worst(mask, [](const GridCell& c, const CellResult& r) { return r.max_step_euclid / c.l; }),
                "largest Euclidean step / min_length over the grid, bounds " + b);
        sum.add("hyp_step_over_l_max_" + b, worst(mask, [](const GridCell& c, const CellResult& r) { return r.max_step_hyp / c.l; }),
                "largest hyperbolic step / min_length over the grid, bounds " + b);
      }
      sum.add("step_over_l_max_v", worst(2, [](const GridCell& c, const CellResult& r) { return r.max_step_euclid / c.l; }),
              "largest Euclidean step / min_length over the grid, V_alg alone");
      sum.add("kick_over_fmax_max", worst(-1, [](const GridCell&, const CellResult& r) { return r.max_kick_ratio; }),
              "largest raw kick |force - control| / F_max over the grid");
      sum.add("speed_over_valg_max", worst(-1, [](const GridCell&, const CellResult& r) { return r.max_speed_ratio; }),
              "largest raw drift velocity |w| / V_alg over the grid");
      // Clamp fractions at the probe cells the paper quotes.
      const double l0 = mc.min_length;
      auto probe = [&](const std::string& key, double h, double r0, int mask, const std::string& what) {
        if (const CellResult* c = find(h, l0, r0, mask)) {
          const std::string where = what + " (h " + short_text(h) + ", min_length " + short_text(l0) + ", r0 " +
                                    short_text(r0) + ")";
          const ProportionInterval ci = wilson_of(c->clamped);
          sum.add(key, c->clamped, "fraction clamped, " + where);
          sum.add(key + "_lo", ci.lo, "95 % Wilson interval of " + key + ", lower end", 2);
          sum.add(key + "_hi", ci.hi, "95 % Wilson interval of " + key + ", upper end", 2);
        }
      };
      const double h_big = cfg.dts.back(), r_in = cfg.probe_interior, r_near = cfg.probe_near;
      for (int mask : kMasks) {
        std::string key = Bounds::of(mask).name();
        std::transform(key.begin(), key.end(), key.begin(), [](char ch) { return ch == '+' ? '_' : char(std::tolower(ch)); });
        probe("clamped_interior_" + key, h_big, r_in, mask, "interior start, large h, bounds " + Bounds::of(mask).name());
      }
      probe("clamped_default_rmax", mc.dt, cfg.radii.back(), 7, "the model's h, largest start radius, all bounds");
      for (double r0 : cfg.radii)
        if (r0 > 0.97 && r0 < cfg.radii.back()) {
          probe("clamped_default_near", mc.dt, r0, 7, "the model's h, start near the boundary, all bounds");
          sum.add("near_radius", r0, "the near-boundary start radius of the probe clamped_default_near");
          break;
        }
      probe("clamped_default_interior", mc.dt, r_in, 7, "the model's h, interior start, all bounds");
      probe("clamped_default_interior_none", mc.dt, r_in, 0, "the model's h, interior start, no bounds");
      probe("clamped_near_all", h_big, r_near, 7, "near start, large h, all bounds");
      probe("clamped_near_f_cf", h_big, r_near, 5, "near start, large h, bounds F+cf");
      probe("clamped_near_none", h_big, r_near, 0, "near start, large h, no bounds");
      const double recompute = worst(-1, [](const GridCell&, const CellResult& r) { return r.recompute_diff; });
      sum.add("recompute_diff", recompute,
              "max |projected recomputed drift - library drift|: the classified positions are the library's");

      // ---- figures: one set per model, named by model_name_of ----
      const std::string mt = models[k].name == "default" ? "" : " [model " + models[k].name + "]";
      auto stem = [&](const std::string& base) { return out.path(model_name_of(models[k], base)); };
      const std::string h0 = format_double(mc.dt), l0s = format_double(l0);
      auto by_subset = [&](const std::string& title, const std::string& x, const Axis& xa, const std::string& y,
                           const Axis& ya, std::vector<std::pair<std::string, std::string>> where) {
        Figure f;
        f.title = title;
        f.x = xa, f.y = ya;
        f.title += mt;
        for (int mask : kMasks) {
          auto wh = where;
          wh.insert(wh.begin(), model_row(models[k]));
          wh.emplace_back("bounds", Bounds::of(mask).name());
          Series sr{csv, x, y, wh, "", "bounds " + Bounds::of(mask).name(), Style::linespoints};
          if (y == "frac_clamped") sr.y_low = "frac_clamped_lo", sr.y_high = "frac_clamped_hi";  // 95 % Wilson
          f.series.push_back(sr);
        }
        return f;
      };
      const Axis frac{"fraction of trajectories clamped by the projection", "1", false, -0.02, 1.02};
      const Axis hx{"step h", "model time", true, {}, {}};
      const std::string lt = ", min_length " + short_text(l0);
      Figure fi = by_subset("projection clamp hits from interior starts, r0 = " + short_text(r_in) + lt, "h", hx,
                            "frac_clamped", frac, {{"r0", format_double(r_in)}, {"min_length", l0s}});
      fi.key = "center left";
      render(fi, stem("clamped_vs_h_interior"));
      Figure fn = by_subset("projection clamp hits from near the boundary, r0 = " + short_text(r_near) + lt, "h", hx,
                            "frac_clamped", frac, {{"r0", format_double(r_near)}, {"min_length", l0s}});
      fn.key = "bottom right";
      render(fn, stem("clamped_vs_h_near"));
      Figure fr = by_subset("projection clamp hits at the model's step h = " + short_text(mc.dt) + lt, "r0",
                            {"start radius r0", "1", false, {}, {}}, "frac_clamped", frac, {{"h", h0}, {"min_length", l0s}});
      fr.key = "top left";
      render(fr, stem("clamped_vs_r0"));
      Figure fg = by_subset("closest approach to the boundary before the projection, r0 = " + short_text(cfg.radii.back()) + lt,
                            "h", hx, "boundary_gap", {"1 - max |z| before the projection", "1", true, {}, {}},
                            {{"r0", format_double(cfg.radii.back())}, {"min_length", l0s}});
      fg.key = "bottom left";
      render(fg, stem("boundary_gap"));
      {
        Figure f;
        f.title = "largest Euclidean displacement per step relative to min_length, r0 = " + short_text(r_near) + mt;
        f.x = hx;
        f.y = {"max |z(n+1) - z(n)| / min_length", "1", true, {}, {}};
        for (double l : cfg.lengths)
          for (int mask : {7, 0})
            f.series.push_back({csv, "h", "max_step_over_l",
                                {model_row(models[k]), {"r0", format_double(r_near)}, {"min_length", format_double(l)},
                                 {"bounds", Bounds::of(mask).name()}},
                                "", "min_length " + short_text(l) + ", bounds " + Bounds::of(mask).name(), Style::linespoints});
        f.slopes.push_back({0, cfg.dts.front(), 1.0, "one min_length per step"});
        f.key = "top left";
        render(f, stem("step_over_l"));
      }
      {
        Figure f;
        f.title = "largest hyperbolic displacement per step relative to min_length, all bounds on" + lt + mt;
        f.x = hx;
        f.y = {"max d(z(n), z(n+1)) / min_length", "1", true, {}, {}};
        for (double r0 : cfg.radii)
          f.series.push_back({csv, "h", "max_hyp_step_over_l",
                              {model_row(models[k]), {"r0", format_double(r0)}, {"min_length", l0s}, {"bounds", "all"}}, "",
                              "r0 = " + short_text(r0), Style::linespoints});
        f.slopes.push_back({0, cfg.dts.front(), 1.0, "one min_length per step"});
        f.key = "top left";
        render(f, stem("hyp_step_over_l"));
      }
    }  // models
    summary.write(out, header);
    // The paper's side-by-side table: each model's worst cells and its clamping at its own h.
    write_models_table(out.path("table_models.csv"), header, summary, models,
                       {{"blow-up max", "blow_up_max"},
                        {"clamped at own h from r0 " + short_text(cfg.probe_interior), "clamped_default_interior"},
                        {"raw kick / F_max max", "kick_over_fmax_max"},
                        {"step / min_length max (all bounds)", "step_over_l_max_all"},
                        {"hyperbolic step / min_length max", "hyp_step_over_l_max_all"}});
    for (const auto& name : out.commit()) std::cout << (opt.out_dir / name).string() << '\n';
  });
}
