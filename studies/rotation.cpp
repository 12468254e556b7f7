// rotation: how well each rotation variant keeps |p| (REFERENCE.md 7.1).
//
// The R sub-step rotates the momentum by the antisymmetric T = (tau/2) beta lambda^-2 F. The
// design says the reference's Boris step keeps |p| exactly; its factor 2 / (1 + sum T_ij^2) uses
// the full Frobenius norm, the classic Boris factor 2 / (1 + sum T_ij^2 / 2) is exact only when T
// acts in one plane, and the Cayley map and exp(2T) are orthogonal for every antisymmetric T.
//
// Part 1 (synthetic): for D in {3, 8, 16, 32}, fields acting in one random plane and random
// antisymmetric fields (all planes at once), and |T| on a log grid, the relative norm error
// | |p+| - |p-| | / |p-| of every variant and its distance from the exact flow exp(2T) p, max and
// mean over random (T, p) samples; log-log slopes fitted in a window above rounding.
//
// Part 2 (world models): every listed model's rollouts (results/model/models.json, --models;
// conditional jumps included) with each variant in the R sub-step, for the model's beta_curl and
// smaller couplings, the same starts and draws for every model; rows carry a `model` column, and
// the default model keeps the summary keys and figure it had alone (common/model_outputs.hpp). Every R
// sub-step records |T| and the relative change of |p| across it: an observer of cwm::rollout()'s
// R sub-steps (integrators/schemes/step_observer.hpp), so what is measured is the model's own step.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <unsupported/Eigen/MatrixFunctions>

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
#include "random/noise.hpp"
#include "integrators/substeps/variant_names.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "model/sample_inputs.hpp"

namespace {

using namespace cwm;
using namespace cwm::study;
namespace fs = std::filesystem;

const std::vector<RotationVariant> kVariants = variant_values<RotationVariant>();
enum class FieldKind { SinglePlane, MultiPlane };
std::string kind_name(FieldKind k) { return k == FieldKind::SinglePlane ? "single-plane" : "multi-plane"; }

struct Config {
  std::vector<int> dims = {3, 8, 16, 32};
  double t_min = 1e-6, t_max = 1e3;  // the trained model's own R sub-steps reach |T| ~ 1e2
  double t_table = 1.0;               // max errors of the table and summary: |T| <= t_table
  int per_decade = 4;                 // |T| grid points per decade
  int samples = 64;                   // random (T, p) pairs per (D, field)
  double fit_lo = 3e-3, fit_hi = 0.1; // slope window in |T|
  double fit_floor = 1e-13;           // errors below this are rounding, not order
  std::string models;                 // default: every model of results/model/models.json
  int model_batch = 16, model_horizon = 10;
  double model_radius = 0.9;          // start radii uniform in [0, model_radius)
  std::vector<double> beta_scales = {1e-4, 1e-3, 1e-2, 1e-1, 1};  // multiples of the model's beta_curl

  ConfigTable table() {
    return ConfigTable()
        .value("dims", dims)
        .value("t_min", t_min)
        .value("t_table", t_table)
        .value("t_max", t_max)
        .value("per_decade", per_decade)
        .option("samples", samples, "random (T, p) pairs per dimension and field", CLI::PositiveNumber)
        .value("fit_lo", fit_lo)
        .value("fit_hi", fit_hi)
        .value("fit_floor", fit_floor)
        .models("models", models)
        .option("model_batch", model_batch, "rollouts per model run", CLI::PositiveNumber)
        .option("model_horizon", model_horizon, "horizon H of each rollout", CLI::PositiveNumber)
        .value("model_radius", model_radius)
        .value("beta_scales", beta_scales);
  }
};

std::vector<double> log_grid(double lo, double hi, int per_decade) {
  const int n = static_cast<int>(std::lround(std::log10(hi / lo) * per_decade));
  std::vector<double> g;
  for (int i = 0; i <= n; ++i) g.push_back(lo * std::pow(10.0, double(i) / per_decade));
  return g;
}

// A unit-Frobenius antisymmetric direction: u v^T - v u^T for a random orthonormal pair (one
// plane), or the antisymmetric part of a Gaussian matrix (generically every plane at once).
Mat<double> random_generator(FieldKind kind, int D, NoiseSource<double>& noise) {
  Mat<double> A(D, D);
  if (kind == FieldKind::SinglePlane) {
    Mat<double> uv(2, D);
    noise.normal(uv);
    RowVec<double> u = uv.row(0).normalized();
    RowVec<double> v = uv.row(1) - uv.row(1).dot(u) * u;
    v.normalize();
    A = u.transpose() * v - v.transpose() * u;
  } else {
    Mat<double> G(D, D);
    noise.normal(G);
    A = G - G.transpose();
  }
  return A / A.norm();
}

// p+ = variant(T) p through the library's rotate(): flat metric (lambda^-2 = 1), tau = 2 and
// beta = 1, so the sub-step's generator (tau/2) beta lambda^-2 F is exactly F = T.
RowVec<double> rotate_with(RotationVariant v, const Mat<double>& T, const RowVec<double>& p) {
  const Index D = T.rows();
  Mat<double> P = p, Z = Mat<double>::Zero(1, D);
  Mat<double> F = Eigen::Map<const Mat<double>>(T.data(), 1, D * D);
  rotate(P, Z, F, 2.0, 1.0, v, Geometry(Metric::Flat));
  return P.row(0);
}

struct SyntheticCell {  // one (D, field, |T|, variant) over all samples
  double norm_max = 0, norm_mean = 0, flow_max = 0, flow_mean = 0;
};

// Every variant at every |T| for one (D, field, sample): norm and flow errors.
struct SampleErrors {
  std::vector<double> norm, flow;  // [t * variants + v]
  CWM_CODEC_FIELDS(norm, flow)
};

SampleErrors synthetic_sample(FieldKind kind, int D, std::uint64_t seed, const std::vector<double>& grid) {
  PhiloxNoise<double> noise(seed);
  const Mat<double> A = random_generator(kind, D, noise);
  Mat<double> pm(1, D);
  noise.normal(pm);
  const RowVec<double> p = pm.row(0);
  const double pn = p.norm();
  SampleErrors e;
  for (double t : grid) {
    const Mat<double> T = t * A;
    const RowVec<double> exact = (Mat<double>(2.0 * T).exp() * p.transpose()).transpose();
    for (RotationVariant v : kVariants) {
      const RowVec<double> q = rotate_with(v, T, p);
      e.norm.push_back(std::abs(q.norm() - pn) / pn);
      e.flow.push_back((q - exact).norm() / pn);
    }
  }
  return e;
}

// Least-squares slope of log10 y against log10 x over x in [lo, hi] and y > floor; NaN with fewer
// than three such points (an exact variant sits at rounding and has no order).
double fitted_slope(const std::vector<double>& x, const std::vector<double>& y, double lo, double hi, double floor) {
  std::vector<std::pair<double, double>> pts;
  for (size_t i = 0; i < x.size(); ++i)
    if (x[i] >= lo * (1 - 1e-12) && x[i] <= hi * (1 + 1e-12) && y[i] > floor)
      pts.emplace_back(std::log10(x[i]), std::log10(y[i]));
  if (pts.size() < 3) return std::nan("");
  Mat<double> X(pts.size(), 2);
  Vec<double> Y(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) X(i, 0) = 1, X(i, 1) = pts[i].first, Y(i) = pts[i].second;
  return X.colPivHouseholderQr().solve(Y)(1);
}

// ---- Part 2: the world model's rollouts with an instrumented R sub-step ----

struct RotationEvent {
  int t, s, b;
  double T_norm, norm_error;
};

// Records every R sub-step of a rollout: |T| = |tau/2 beta lambda^-2| |F|_Frobenius and the
// relative change of |p|, per sample, with the step's (t, s) among the H x N steps.
class RotationRecorder {
 public:
  RotationRecorder(Index N, std::vector<RotationEvent>& events) : N_(N), events_(events) {}
  void before(const SubStepEvent<double>& e) {
    if (e.index == 0) ++step_;
    if (e.letter() == 'R') norms_ = geom::norms(e.p());
  }
  void after(const SubStepEvent<double>& e) {
    if (e.letter() != 'R' || !e.rotated()) return;
    const StepParams& par = e.c.params();
    const Vec<double> after = geom::norms(e.p());
    const int t = int(step_ / N_), s = int(step_ % N_);
    for (Index b = 0; b < e.z().rows(); ++b) {
      const double scale = e.tau / 2.0 * par.beta_curl * inverse_metric_at(e.z().row(b).squaredNorm(), par.geometry());
      events_.push_back({t, s, int(b), std::abs(scale) * e.curl().row(b).norm(), std::abs(after(b) - norms_(b)) / norms_(b)});
    }
  }

 private:
  Index N_;
  long step_ = -1;
  Vec<double> norms_;
  std::vector<RotationEvent>& events_;
};

// The model's forward rollout with `par`, recording its rotations.
std::vector<RotationEvent> recorded_rollout(const WorldModel<double>& m, const RolloutInputs& in, const StepParams& par,
                                            std::uint64_t noise_seed) {
  PhiloxNoise<double> noise(noise_seed);
  std::vector<RotationEvent> events;
  rollout(m, in.z0, in.actions, in.rw0, noise, seed_scheme(), par, RotationRecorder(m.config().n_refine_steps, events));
  return events;
}

// ---- figures ----

Figure norm_error_figure(const fs::path& csv, int D, FieldKind kind, const std::string& stat) {
  Figure f;
  f.title = "rotation norm error, " + kind_name(kind) + " fields, D = " + std::to_string(D) + " (" + stat +
            " over samples)";
  f.x = {"field strength |T| (Frobenius)", "1", true, {}, 1.0};  // the asymptotic regime; large |T|: model figure
  f.y = {"relative norm error ||p+| - |p-|| / |p-|", "1", true, {}, {}};
  for (RotationVariant v : kVariants)
    f.series.push_back({csv, "T_norm", "norm_error_" + stat,
                        {{"dim", std::to_string(D)}, {"field", kind_name(kind)}, {"variant", to_string(v)}},
                        "", to_string(v), Style::linespoints});
  f.slopes.push_back({2, 0.1, 0.02, "slope 2"});
  f.slopes.push_back({4, 0.1, 2.5e-5, "slope 4"});
  f.key = "top left";
  return f;
}

Figure dimension_figure(const fs::path& csv, const std::vector<int>& dims, RotationVariant v) {
  Figure f;
  f.title = to_string(v) + ": norm error against dimension (max over samples)";
  f.x = {"field strength |T| (Frobenius)", "1", true, {}, 1.0};  // the asymptotic regime; large |T|: model figure
  f.y = {"relative norm error ||p+| - |p-|| / |p-|", "1", true, {}, {}};
  for (int D : dims)
    for (FieldKind k : {FieldKind::SinglePlane, FieldKind::MultiPlane})
      f.series.push_back({csv, "T_norm", "norm_error_max",
                          {{"dim", std::to_string(D)}, {"field", kind_name(k)}, {"variant", to_string(v)}}, "",
                          "D = " + std::to_string(D) + ", " + kind_name(k),
                          k == FieldKind::SinglePlane ? Style::points : Style::linespoints});
  f.slopes.push_back({4, 0.1, 2.5e-5, "slope 4"});
  return f;
}

Figure flow_error_figure(const fs::path& csv, int D) {
  Figure f;
  f.title = "distance from the exact flow exp(2T) p, multi-plane fields, D = " + std::to_string(D);
  f.x = {"field strength |T| (Frobenius)", "1", true, {}, 1.0};  // the asymptotic regime; large |T|: model figure
  f.y = {"relative flow error |p+ - exp(2T) p| / |p-|", "1", true, {}, {}};
  // exp is the reference flow itself (its distance is exactly 0), so it has no curve here.
  for (RotationVariant v : kVariants)
    if (v != RotationVariant::Exp)
      f.series.push_back({csv, "T_norm", "flow_error_max",
                        {{"dim", std::to_string(D)}, {"field", "multi-plane"}, {"variant", to_string(v)}}, "",
                        to_string(v), Style::linespoints});
  f.slopes.push_back({2, 0.1, 0.02, "slope 2"});
  f.slopes.push_back({3, 0.1, 1e-3, "slope 3"});
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  const RankSession ranks(argc, argv);
  Config cfg;
  const ConfigTable table = cfg.table();
  const StudyOptions opt = parse_cli(
      argc, argv, "rotation",
      "Norm error of each rotation variant against field strength |T| and dimension, on synthetic "
      "single- and multi-plane fields and inside the default world model's rollouts",
      [&](CLI::App& app) { table.add_options(app); });
  return guarded("rotation", [&] {
    if (opt.quick) {
      cfg.dims = {3, 16};
      cfg.samples = 8;
      cfg.per_decade = 2;
      cfg.model_batch = 4;
      cfg.model_horizon = 3;
      cfg.beta_scales = {1e-3, 1};
    }
    if (std::find(cfg.beta_scales.begin(), cfg.beta_scales.end(), 1.0) == cfg.beta_scales.end())
      throw InputError("rotation: the beta_curl multipliers must include 1 (the model's own coupling)");
    const std::vector<StudyModel> models = select_models(cfg.models);
    std::vector<WorldModel<double>> wms;
    for (const StudyModel& m : models) {
      wms.push_back(load_world_model(m.weights.string()));
      if (!wms.back().config().use_boris)
        throw InputError("rotation: the model " + m.name + " has no curl field (use_boris false)");
    }
    const size_t nmod = models.size();

    OutputDir out(opt.out_dir);
    nlohmann::json config = table.json();
    config["models"] = models_config(models);
    const CsvHeader header = make_header(opt, config);
    const std::vector<double> grid = log_grid(cfg.t_min, cfg.t_max, cfg.per_decade);
    const std::vector<FieldKind> kinds = {FieldKind::SinglePlane, FieldKind::MultiPlane};
    const size_t n_items = cfg.dims.size() * kinds.size() * cfg.samples;
    const size_t n_model = cfg.beta_scales.size() * kVariants.size();  // runs per model
    Progress progress("rotation", n_items + nmod * n_model);

    // Part 1: every sample on its own seed; aggregated after the parallel loop, in a fixed order.
    std::vector<SampleErrors> samples(n_items);
    distributed_for(
        n_items, opt.threads,
        [&](size_t i) {
          const size_t k = (i / cfg.samples) % kinds.size(), d = i / (cfg.samples * kinds.size());
          samples[i] = synthetic_sample(kinds[k], cfg.dims[d], derive_seed(opt.seed, i), grid);
          progress.advance();
        },
        [&](size_t i) { return std::tie(samples[i]); });

    const size_t nv = kVariants.size();
    CsvWriter syn(out.path("synthetic.csv"), header,
                  {"dim", "field", "variant", "T_norm", "norm_error_max", "norm_error_mean", "flow_error_max",
                   "flow_error_mean", "samples"});
    CsvWriter slopes(out.path("slopes.csv"), header,
                     {"dim", "field", "variant", "norm_error_slope", "flow_error_slope", "max_norm_error",
                      "norm_error_at_0.1"});
    // (D, field, variant) -> aggregated curve, for the summary.
    std::map<std::tuple<int, std::string, std::string>, std::vector<SyntheticCell>> curves;
    for (size_t d = 0; d < cfg.dims.size(); ++d)
      for (size_t k = 0; k < kinds.size(); ++k)
        for (size_t v = 0; v < nv; ++v) {
          std::vector<SyntheticCell> cells(grid.size());
          for (size_t t = 0; t < grid.size(); ++t) {
            SyntheticCell& c = cells[t];
            for (int s = 0; s < cfg.samples; ++s) {
              const SampleErrors& e = samples[(d * kinds.size() + k) * cfg.samples + s];
              const double ne = e.norm[t * nv + v], fe = e.flow[t * nv + v];
              c.norm_max = std::max(c.norm_max, ne), c.flow_max = std::max(c.flow_max, fe);
              c.norm_mean += ne / cfg.samples, c.flow_mean += fe / cfg.samples;
            }
            syn.row({cfg.dims[d], kind_name(kinds[k]), to_string(kVariants[v]), grid[t], c.norm_max, c.norm_mean,
                     c.flow_max, c.flow_mean, cfg.samples});
          }
          std::vector<double> nm, fm;
          double max_err = 0, at01 = std::nan("");
          for (size_t t = 0; t < grid.size(); ++t) {
            nm.push_back(cells[t].norm_max), fm.push_back(cells[t].flow_max);
            if (grid[t] <= cfg.t_table * (1 + 1e-12)) max_err = std::max(max_err, cells[t].norm_max);
            if (std::abs(std::log10(grid[t] / 0.1)) < 1e-9) at01 = cells[t].norm_max;
          }
          slopes.row({cfg.dims[d], kind_name(kinds[k]), to_string(kVariants[v]),
                      fitted_slope(grid, nm, cfg.fit_lo, cfg.fit_hi, cfg.fit_floor),
                      fitted_slope(grid, fm, cfg.fit_lo, cfg.fit_hi, cfg.fit_floor), max_err, at01});
          curves[{cfg.dims[d], kind_name(kinds[k]), to_string(kVariants[v])}] = std::move(cells);
        }
    syn.close();
    slopes.close();
    {
      // The paper's table: per variant and field, the orders at the reference dimension and the
      // largest norm error in D = 3 (where every antisymmetric T is one plane) and above.
      const int Dref = std::find(cfg.dims.begin(), cfg.dims.end(), 16) != cfg.dims.end() ? 16 : cfg.dims.back();
      const CsvTable all = CsvTable::read(out.path("slopes.csv"));
      CsvHeader th = header;
      th.extra.emplace_back("digits", "3");
      std::vector<int> above3;
      for (int D : cfg.dims)
        if (D > 3) above3.push_back(D);
      std::string big = "max norm error D=";
      if (!above3.empty())
        big += std::to_string(above3.front()) + (above3.size() > 1 ? " to " + std::to_string(above3.back()) : "");
      CsvWriter tab(out.path("table_orders.csv"), th,
                    {"variant", "field", "norm-error order", "flow-error order", "max norm error D=3", big});
      for (RotationVariant v : kVariants)
        for (FieldKind k : kinds) {
          const CsvTable r = all.where("variant", to_string(v)).where("field", kind_name(k));
          double d3 = std::nan(""), above = 0;
          for (size_t i = 0; i < r.rows(); ++i) {
            double D = 0, e = 0;
            parse_double(r.cell(i, "dim"), D), parse_double(r.cell(i, "max_norm_error"), e);
            if (D == 3) d3 = e;
            else above = std::max(above, e);
          }
          const CsvTable ref = r.where("dim", std::to_string(Dref));
          tab.row({to_string(v), kind_name(k), ref.numbers("norm_error_slope").at(0), ref.numbers("flow_error_slope").at(0),
                   d3, above});
        }
      tab.close();
    }

    // Part 2: the world models. One rollout per (model, beta scale, variant), the same starts and
    // noise for all (the models share their configuration's shapes; inputs from the first).
    const RolloutInputs in = sample_rollout_inputs(wms.front().config(), cfg.model_batch, cfg.model_horizon,
                                                   cfg.model_radius, derive_seed(opt.seed, 1u << 20));
    const std::uint64_t noise_seed = derive_seed(opt.seed, (1u << 20) + 1);
    std::vector<std::vector<RotationEvent>> runs(nmod * n_model);  // [model * n_model + i]
    distributed_for(
        nmod * n_model, opt.threads,
        [&](size_t j) {
          const WorldModel<double>& model = wms[j / n_model];
          const size_t i = j % n_model;
          StepParams par = reference_step_params(model);
          par.beta_curl *= cfg.beta_scales[i / nv];
          par.rotation = kVariants[i % nv];
          runs[j] = recorded_rollout(model, in, par, noise_seed);
          progress.advance();
        },
        [&](size_t j) { return std::tie(runs[j]); });

    CsvWriter ev(out.path("model_events.csv"), header,
                 {"model", "beta_curl", "beta_scale", "variant", "t", "substep", "sample", "T_norm", "norm_error"});
    CsvWriter ms(out.path("model.csv"), header,
                 {"model", "beta_curl", "beta_scale", "variant", "events", "T_norm_median", "T_norm_max",
                  "norm_error_max", "norm_error_mean"});
    struct ModelStats {
      double T_median = 0, T_max = 0, err_max = 0, err_mean = 0;
    };
    std::vector<std::map<std::pair<size_t, std::string>, ModelStats>> model_stats(nmod);  // [model]
    for (size_t j = 0; j < nmod * n_model; ++j) {
      const size_t k = j / n_model, i = j % n_model;
      const double scale = cfg.beta_scales[i / nv], beta = wms[k].config().beta_curl * scale;
      const std::string vname = to_string(kVariants[i % nv]);
      std::vector<double> Ts;
      double emax = 0, emean = 0;
      for (const RotationEvent& e : runs[j]) {
        ev.row({models[k].name, beta, scale, vname, e.t, e.s, e.b, e.T_norm, e.norm_error});
        Ts.push_back(e.T_norm);
        emax = std::max(emax, e.norm_error);
        emean += e.norm_error / double(runs[j].size());
      }
      std::sort(Ts.begin(), Ts.end());
      ms.row({models[k].name, beta, scale, vname, Ts.size(), Ts[Ts.size() / 2], Ts.back(), emax, emean});
      model_stats[k][{i / nv, vname}] = {Ts[Ts.size() / 2], Ts.back(), emax, emean};
    }
    ev.close();
    ms.close();

    // Summary: the headline numbers of the paper.
    Summary sum;
    const int Dref = std::find(cfg.dims.begin(), cfg.dims.end(), 16) != cfg.dims.end() ? 16 : cfg.dims.back();
    const CsvTable st = CsvTable::read(out.path("slopes.csv"));
    auto slope_of = [&](int D, const std::string& field, const std::string& v, const std::string& col) {
      const CsvTable r = st.where("dim", std::to_string(D)).where("field", field).where("variant", v);
      return r.numbers(col).at(0);
    };
    // Largest norm error over |T| <= t_table (the asymptotic regime the table and figures show).
    auto max_at = [&](int D, const std::string& v, const std::string& field) {
      double m = 0;
      const auto& cells = curves.at({D, field, v});
      for (size_t t = 0; t < grid.size(); ++t)
        if (grid[t] <= cfg.t_table * (1 + 1e-12)) m = std::max(m, cells[t].norm_max);
      return m;
    };
    auto max_over = [&](const std::string& v, const std::string& field, bool skip_d3) {
      double m = 0;
      for (int D : cfg.dims)
        if (!(skip_d3 && D == 3)) m = std::max(m, max_at(D, v, field));
      return m;
    };
    sum.add("ref_dim", Dref, "dimension of the headline slopes");
    sum.add("fit_lo", cfg.fit_lo, "lower end of the |T| window of the fitted slopes");
    sum.add("fit_hi", cfg.fit_hi, "upper end of the |T| window of the fitted slopes");
    sum.add("fit_floor", cfg.fit_floor, "errors below this are rounding and are not fitted");
    sum.add("probe_t", 0.1, "the |T| of the *_at_tenth errors");
    sum.add("t_grid_max", grid.back(), "largest |T| of the synthetic grid");
    sum.add("t_table", cfg.t_table, "the max_* errors of the table and the summary are over |T| <= t_table");
    sum.add("samples", cfg.samples, "random (T, p) pairs per dimension and field");
    sum.add("dim_min", *std::min_element(cfg.dims.begin(), cfg.dims.end()), "smallest dimension of the synthetic fields");
    sum.add("dim_max", *std::max_element(cfg.dims.begin(), cfg.dims.end()), "largest dimension of the synthetic fields");
    sum.add("dim_count", cfg.dims.size(), "number of dimensions of the synthetic fields");
    sum.add("boris_reference_slope_multi", slope_of(Dref, "multi-plane", "boris-reference", "norm_error_slope"),
            "log-log slope of the boris-reference norm error against |T|, multi-plane fields");
    sum.add("boris_reference_slope_single", slope_of(Dref, "single-plane", "boris-reference", "norm_error_slope"),
            "log-log slope of the boris-reference norm error against |T|, single-plane fields");
    sum.add("boris_slope_multi", slope_of(Dref, "multi-plane", "boris", "norm_error_slope"),
            "log-log slope of the classic Boris norm error against |T|, multi-plane fields");
    sum.add("naive_slope", slope_of(Dref, "multi-plane", "naive", "norm_error_slope"),
            "log-log slope of the naive rotation's norm error against |T|");
    sum.add("cayley_flow_slope", slope_of(Dref, "multi-plane", "cayley", "flow_error_slope"),
            "log-log slope of the Cayley map's distance from exp(2T) p against |T|");
    sum.add("boris_flow_slope", slope_of(Dref, "multi-plane", "boris", "flow_error_slope"),
            "log-log slope of the classic Boris distance from exp(2T) p against |T|");
    sum.add("boris_reference_error_at_tenth", slope_of(Dref, "multi-plane", "boris-reference", "norm_error_at_0.1"),
            "boris-reference max norm error at |T| = 0.1, multi-plane fields");
    sum.add("boris_error_at_tenth", slope_of(Dref, "multi-plane", "boris", "norm_error_at_0.1"),
            "classic Boris max norm error at |T| = 0.1, multi-plane fields");
    sum.add("naive_error_at_tenth", slope_of(Dref, "multi-plane", "naive", "norm_error_at_0.1"),
            "naive max norm error at |T| = 0.1, multi-plane fields");
    sum.add("boris_reference_max_error", max_over("boris-reference", "multi-plane", false),
            "boris-reference max norm error over every D and |T| <= t_table, multi-plane fields");
    sum.add("boris_single_max_error", max_over("boris", "single-plane", false),
            "classic Boris max norm error over every D and |T| <= t_table, single-plane fields (rounding)");
    {
      // boris-tan's point: on one plane it turns by exp(2T)'s angle, so its flow error is rounding there.
      double flow = 0;
      for (int D : cfg.dims) {
        const auto& cells = curves.at({D, "single-plane", "boris-tan"});
        for (size_t t = 0; t < grid.size(); ++t)
          if (grid[t] <= cfg.t_table * (1 + 1e-12)) flow = std::max(flow, cells[t].flow_max);
      }
      sum.add("boris_tan_single_flow_max_error", flow,
              "boris-tan max distance from exp(2T) p over every D and |T| <= t_table, single-plane fields (rounding)");
    }
    if (std::find(cfg.dims.begin(), cfg.dims.end(), 3) != cfg.dims.end())
      sum.add("boris_dthree_multi_max_error", max_at(3, "boris", "multi-plane"),
              "classic Boris max norm error for D = 3 random fields, |T| <= t_table (every 3 x 3 antisymmetric T is one plane)");
    sum.add("boris_multi_max_error", max_over("boris", "multi-plane", true),
            "classic Boris max norm error over D > 3 and |T| <= t_table, multi-plane fields");
    sum.add("cayley_max_error", std::max(max_over("cayley", "multi-plane", false), max_over("cayley", "single-plane", false)),
            "Cayley map max norm error over every D, field and |T| <= t_table (rounding)");
    sum.add("exp_max_error", std::max(max_over("exp", "multi-plane", false), max_over("exp", "single-plane", false)),
            "exp(2T) max norm error over every D, field and |T| <= t_table (rounding)");
    // The model's own coupling (multiplier 1) and the smallest multiplier.
    const size_t own = std::find(cfg.beta_scales.begin(), cfg.beta_scales.end(), 1.0) - cfg.beta_scales.begin();
    const size_t small = std::min_element(cfg.beta_scales.begin(), cfg.beta_scales.end()) - cfg.beta_scales.begin();
    sum.add("model_small_beta_scale", cfg.beta_scales[small], "smallest beta_curl multiplier of the model runs");
    sum.add("models", nmod, "world models the study ran on");
    for (size_t k = 0; k < nmod; ++k) {
      ModelSummary mod(sum, models[k]);
      const auto& stats = model_stats[k];
      mod.add("model_beta_curl", wms[k].config().beta_curl, "beta_curl of the model");
      mod.add("model_events", runs[k * n_model].size(), "R sub-steps (sample x step) per model run");
      mod.add("model_t_median", stats.at({own, "boris-reference"}).T_median,
              "median |T| of the R sub-steps in the model's rollouts at its own beta_curl");
      mod.add("model_t_max", stats.at({own, "boris-reference"}).T_max,
              "largest |T| of any R sub-step in the model's rollouts at its own beta_curl");
      mod.add("model_small_t_max", stats.at({small, "boris-reference"}).T_max,
              "largest |T| in the model's rollouts at the smallest beta_curl multiplier");
      for (RotationVariant v : kVariants) {
        std::string key = to_string(v);
        std::replace(key.begin(), key.end(), '-', '_');
        const ModelStats& o = stats.at({own, to_string(v)});
        mod.add("model_" + key + "_max_error", o.err_max,
                to_string(v) + " max norm error over the model's rollouts at its own beta_curl");
        mod.add("model_" + key + "_mean_error", o.err_mean,
                to_string(v) + " mean norm error over the model's rollouts at its own beta_curl");
        mod.add("model_small_" + key + "_max_error", stats.at({small, to_string(v)}).err_max,
                to_string(v) + " max norm error in the model's rollouts at the smallest beta_curl multiplier");
      }
    }
    sum.write(out, header);
    {
      // The paper's side-by-side table of the models at their own coupling.
      CsvHeader th = header;
      th.extra.emplace_back("digits", "3");
      CsvWriter tab(out.path("table_models.csv"), th,
                    {"model", "beta_curl", "median |T|", "max |T|", "boris-reference max error", "Cayley max error",
                     "naive max error"});
      for (size_t k = 0; k < nmod; ++k) {
        const auto& st = model_stats[k];
        tab.row({models[k].name, wms[k].config().beta_curl, st.at({own, "boris-reference"}).T_median,
                 st.at({own, "boris-reference"}).T_max, st.at({own, "boris-reference"}).err_max,
                 st.at({own, "cayley"}).err_max, st.at({own, "naive"}).err_max});
      }
      tab.close();
    }

    // Figures, drawn from the staged CSVs.
    const fs::path syn_csv = out.path("synthetic.csv"), ev_csv = out.path("model_events.csv");
    render(norm_error_figure(syn_csv, Dref, FieldKind::MultiPlane, "max"), out.path("norm_error_multi_plane"));
    render(norm_error_figure(syn_csv, Dref, FieldKind::SinglePlane, "max"), out.path("norm_error_single_plane"));
    render(dimension_figure(syn_csv, cfg.dims, RotationVariant::Boris), out.path("boris_dimension"));
    render(dimension_figure(syn_csv, cfg.dims, RotationVariant::BorisReference), out.path("boris_reference_dimension"));
    render(flow_error_figure(syn_csv, Dref), out.path("flow_error"));
    // One figure per model (up to one point series per variant each): model_norm_error for the
    // default, model_norm_error_<model> for the others, on the same axes.
    for (size_t k = 0; k < nmod; ++k) {
      Figure f;
      f.title = "norm error across the R sub-step in the rollouts of model " + models[k].name;
      f.x = {"field strength |T| of the sub-step (Frobenius)", "1", true, {}, {}};
      f.y = {"relative norm error ||p+| - |p-|| / |p-|", "1", true, {}, {}};
      for (RotationVariant v : kVariants) {
        // A variant whose every event is exactly norm-preserving has nothing to draw on a log axis.
        bool any = false;
        for (size_t i = 0; i < n_model; ++i)
          if (kVariants[i % nv] == v)
            for (const auto& e : runs[k * n_model + i]) any = any || e.norm_error > 0;
        if (any)
          f.series.push_back({ev_csv, "T_norm", "norm_error", {model_row(models[k]), {"variant", to_string(v)}}, "",
                              "model, " + to_string(v), Style::points});
      }
      f.series.push_back({syn_csv, "T_norm", "norm_error_max",
                          {{"dim", std::to_string(Dref)}, {"field", "multi-plane"}, {"variant", "boris-reference"}},
                          "", "synthetic max, boris-reference, D = " + std::to_string(Dref), Style::lines});
      f.series.push_back({syn_csv, "T_norm", "norm_error_max",
                          {{"dim", std::to_string(Dref)}, {"field", "multi-plane"}, {"variant", "naive"}}, "",
                          "synthetic max, naive, D = " + std::to_string(Dref), Style::lines});
      render(f, out.path(model_name_of(models[k], "model_norm_error")));
    }
    for (const auto& name : out.commit()) std::cout << (opt.out_dir / name).string() << '\n';
  });
}
