// learned_curl: Phase-2 training as the object of study (issue 14 item 1, and item 4's
// measurements on the model the PyTorch implementation trained).
//
// The shipped model's learned curl has |T| ~ 1e2 where the teacher that made its data has
// |T| ~ 1e-4 (T = (tau/2) beta lambda^-2 F, the Boris generator of the R sub-step). This study
// reads what training did and asks the trained models why.
//
// Part 1 (the training runs; read, not run): results/learned_curl/runs/ (manifest.csv and every
// run's evaluation log, written by scripts/train-learned-curl.sh with `cwm train --eval-every`).
// Per config (d_model, rotation variant, teacher temperature, curl-size penalty; 3 seeds each) the
// curl instruments and the loss terms against the optimiser step, and per config the final and the
// largest median |T|, the step where it first exceeds 1, the final geodesic loss and what the
// variant or penalty costs in it against d128-ref. The data's scale is the teacher's own curl,
// evaluated from the data definition at the data's frames.
//
// Part 2 (the trained models of results/model/models.json): on a fixed evaluation batch (the first
// sequences of the default model's training data, regenerated from its weights' metadata by
// cwm make-data's code path, common/training_data.hpp) with fixed thermostat draws, what each
// model's R sub-step does to p (curl instruments, train/curl_instruments.hpp) and the Phase-2 loss
// along a scaling F -> s F of the curl head's output (common/curl_scaling.hpp), evaluated with
// boris-reference, cayley and exp in the R sub-step; and the PyTorch-trained model against cwm's
// own d_model-32 runs at the step count of the PyTorch run (its log parsed, not typed).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <numeric>
#include <set>

#include "common/config_table.hpp"
#include "common/csv.hpp"
#include "common/curl_scaling.hpp"
#include "common/distributed_for.hpp"
#include "common/figure.hpp"
#include "common/output_dir.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "common/provenance.hpp"
#include "common/rank_session.hpp"
#include "common/study_cli.hpp"
#include "common/study_models.hpp"
#include "common/summary.hpp"
#include "common/torch_training_log.hpp"
#include "common/training_data.hpp"
#include "common/training_runs.hpp"
#include "random/noise.hpp"
#include "integrators/substeps/variant_names.hpp"
#include "losses/phase2.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "train/curl_instruments.hpp"
#include "train/quantile.hpp"

namespace cwm {
// A loss is its named terms (what travels between MPI ranks, distributed_for).
CWM_CODEC_FIELDS_OF(LossResult, l, l.terms)
}  // namespace cwm

namespace {

using namespace cwm;
using namespace cwm::study;
namespace fs = std::filesystem;

struct Config {
  std::string runs_dir = "results/learned_curl/runs";  // relative to the source tree unless absolute
  std::string models = "all";
  std::string torch_log = "results/model/torch-d32.train.log";
  std::string torch_model = "torch-d32";   // the listed model the torch log belongs to
  std::string reference_config = "d128-ref";  // the geodesic cost of every other config is against it
  std::string compare_config = "d32-ref";     // cwm's own training of the PyTorch run's settings
  int eval_sequences = 256;                // the first sequences of the default data (the trainer's eval subset)
  std::vector<double> scales = {0,   0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0,
                                1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2.0};
  std::vector<double> small_scales = {1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2};  // the log-spaced end near 0
  // A chosen subset of the rotation variants: the reference's and the two orthogonal maps the
  // training sweep trains with (the others have no backward pass).
  std::vector<std::string> scan_rotations = {"boris-reference", "cayley", "exp"};
  double data_scale_factor = 10;  // "at the data's scale": median |T| within this factor of the teacher's
  double exceed_level = 1;        // the first step median |T| exceeds this (the R map's large-|T| regime)

  ConfigTable table() {
    return ConfigTable()
        .option("runs_dir", runs_dir, "directory of the training sweep (manifest.csv and the runs' logs)")
        .models("models", models)
        .option("torch_log", torch_log, "training log of the PyTorch-trained model")
        .value("torch_model", torch_model)
        .option("reference_config", reference_config, "config of the sweep every other config's geodesic cost is against")
        .option("compare_config", compare_config, "config of the sweep compared with the PyTorch run at its step count")
        .option("eval_sequences", eval_sequences, "sequences of the evaluation batch", CLI::PositiveNumber)
        .value("scales", scales)
        .value("small_scales", small_scales)
        .value("scan_rotations", scan_rotations)
        .value("data_scale_factor", data_scale_factor)
        .value("exceed_level", exceed_level);
  }
};

fs::path in_source(const std::string& p) { return fs::path(p).is_absolute() ? fs::path(p) : source_dir() / p; }

// "d128-ref" -> "d128_ref": config and model names as summary keys and file stems.
std::string key_of(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](char c) { return c == '-' || c == '.' ? '_' : char(std::tolower(c)); });
  return s;
}

struct MeanSpread {
  double mean = std::nan(""), sd = std::nan("");
  int n = 0;
};
// Mean and sample standard deviation of the finite values (sd 0 for one value).
MeanSpread mean_spread(const std::vector<double>& v) {
  MeanSpread m;
  std::vector<double> f;
  for (double x : v)
    if (std::isfinite(x)) f.push_back(x);
  m.n = int(f.size());
  if (f.empty()) return m;
  m.mean = std::accumulate(f.begin(), f.end(), 0.0) / double(f.size());
  double ss = 0;
  for (double x : f) ss += (x - m.mean) * (x - m.mean);
  m.sd = f.size() > 1 ? std::sqrt(ss / double(f.size() - 1)) : 0.0;
  return m;
}

// The significant digits of `mean` that its seed spread supports: down to the decimal place of
// the spread's leading digit (two digits when there is no spread to judge by), 1 to 4.
int supported_digits(const MeanSpread& m) {
  if (!std::isfinite(m.mean) || m.mean == 0) return 2;
  if (!(m.sd > 0) || m.n < 2) return 2;
  const int d = int(std::floor(std::log10(std::abs(m.mean)))) - int(std::floor(std::log10(m.sd))) + 1;
  return std::clamp(d, 1, 4);
}

double median_of(std::vector<double> v) {
  std::vector<double> f;
  for (double x : v)
    if (std::isfinite(x)) f.push_back(x);
  if (f.empty()) return std::nan("");
  return train::quantile(f, 0.5);
}

// ---- Part 1: the training runs ----

struct RunStats {
  double final_T = 0, max_T = 0, first_exceed = std::nan(""), final_geodesic = 0;
  long final_step = 0;
};

RunStats run_stats(const TrainingRun& r, double exceed_level) {
  const std::vector<double> steps = r.eval.numbers("step"), T = r.eval.numbers("curl_T_q50"),
                            geo = r.eval.numbers("eval_geodesic");
  RunStats s;
  s.final_step = long(steps.back());
  s.final_T = T.back(), s.final_geodesic = geo.back();
  s.max_T = *std::max_element(T.begin(), T.end());
  for (size_t i = 0; i < T.size(); ++i)
    if (T[i] > exceed_level) {
      s.first_exceed = steps[i];
      break;
    }
  return s;
}

// The columns of the eval logs, in first-appearance order over the runs.
std::vector<std::string> eval_log_columns(const std::vector<TrainingRun>& runs) {
  std::vector<std::string> cols;
  for (const auto& r : runs)
    for (const auto& c : r.eval.columns())
      if (c != "step" && c != "epoch" && std::find(cols.begin(), cols.end(), c) == cols.end()) cols.push_back(c);
  return cols;
}

// The loss-term columns of the eval logs: eval_<term> for every term a Phase-2 loss reports
// (the reference's and the curl-size penalty's), whatever the instruments add beside them.
std::vector<std::string> loss_term_columns(const std::vector<std::string>& cols, const std::vector<std::string>& terms) {
  std::vector<std::string> out;
  for (const auto& t : terms)
    if (std::find(cols.begin(), cols.end(), "eval_" + t) != cols.end()) out.push_back("eval_" + t);
  return out;
}

// ---- Part 2: the models ----

// |T| = (h/2) beta lambda^-2(z) |F(z, a)|_F at the data's frames 0..T-2 with the frame's action
// (the PyTorch log's measure, ../shared/models/README.md), for any curl F given as a function.
template <class CurlAt>
std::vector<double> generator_norms_at_frames(const data::LatentDataset& ds, Index rows, const StepParams& par,
                                              CurlAt&& curl_at) {
  std::vector<double> out;
  const Index D = ds.D, A = ds.A;
  const double tau = par.h * letter_totals(seed_scheme()).of('R');
  for (Index t = 0; t + 1 < ds.T; ++t) {
    const Mat<double> z = ds.z_all.block(0, t * D, rows, D), a = ds.actions.block(0, t * A, rows, A);
    const Mat<double> F = curl_at(z, a);
    for (Index b = 0; b < rows; ++b)
      out.push_back(std::abs(tau / 2.0 * par.beta_curl * inverse_metric_at(z.row(b).squaredNorm(), par.geometry())) *
                    F.row(b).norm());
  }
  return out;
}

struct ScanPoint {
  LossResult loss;
  train::CurlInstruments curl;  // plain numbers: the codec sends their bytes
  double T2_mean = 0;  // mean ||T||_F^2 over the R sub-steps: the curl-size penalty's term
  CWM_CODEC_FIELDS(loss, curl, T2_mean)
};

struct LoadedModel {
  StudyModel info;
  WorldModel<double> model;  // jumps off (the Phase-2 setup), as trained
};

LoadedModel load_for_phase2(const StudyModel& sm) {
  const WorldModel<double> m = load_world_model(sm.weights.string());
  ModelConfig c = m.config();
  if (!c.use_boris) throw InputError("learned_curl: model " + sm.name + " has no curl (use_boris false)");
  c.use_jump = false;
  return {sm, WorldModel<double>(c, m.params())};
}

ScanPoint scan_point(const WorldModel<double>& m, double s, RotationVariant v, const Phase2Batch& batch,
                     std::uint64_t noise_seed) {
  const WorldModel<double> scaled = with_scaled_curl(m, s);
  ScanPoint p;
  {
    PhiloxNoise<double> noise(noise_seed);
    p.loss = phase2_loss(scaled, batch, LossConfig{}, noise, v);
  }
  PhiloxNoise<double> noise(noise_seed);  // the same thermostat draws: the loss's rollout
  const std::vector<train::CurlSample> samples = train::record_curl(scaled, batch, noise, phase2_step_params(scaled, v));
  p.curl = train::summarize_curl(samples);
  for (const auto& c : samples) p.T2_mean += c.T * c.T / double(samples.size());
  return p;
}

// ---- figures ----

// Whether a loss term's curve belongs on a log axis of loss terms: positive everywhere (a log axis
// shows nothing else) and above rounding somewhere. The reference's Hodge term is (a + b) - a - b,
// rounding by construction (the hodge study); drawn, it would squash every other term into a line.
// Terms left out are still in the CSVs.
bool plottable_on_log_axis(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return x > 0; }) &&
         *std::max_element(v.begin(), v.end()) > 1e-12;
}

Figure by_step(const std::string& title, const std::string& ylabel, bool logy) {
  Figure f;
  f.title = title;
  f.x = {"optimiser step", "", false, {}, {}};
  f.y = {ylabel, "", logy, {}, {}};
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  const RankSession ranks(argc, argv);
  Config cfg;
  const ConfigTable table = cfg.table();
  const StudyOptions opt = parse_cli(
      argc, argv, "learned_curl",
      "Phase-2 training and the learned curl: the training sweep's curl instruments and losses against the "
      "step, and at every trained model what the R sub-step does to p and the loss along a scaling of the curl",
      [&](CLI::App& app) { table.add_options(app); });
  return guarded("learned_curl", [&] {
    if (opt.quick) {
      cfg.eval_sequences = std::min(cfg.eval_sequences, 16);
      cfg.scales = {0, 0.5, 1, 2};
      cfg.small_scales = {1e-2};
      if (cfg.models == "all") cfg.models = cfg.torch_model;  // one model, the small one
    }
    std::vector<RotationVariant> rotations;
    for (const auto& r : cfg.scan_rotations) rotations.push_back(parse_rotation_variant(r));

    // ---- inputs: everything is read and checked before anything is computed ----
    const std::vector<std::string> curl_columns = [] {
      std::vector<std::string> c;
      for (const auto& [name, value] : train::CurlInstruments{}.named()) c.push_back(name);
      return c;
    }();
    std::vector<std::string> required = curl_columns;
    required.push_back("eval_geodesic");
    const std::vector<TrainingRun> runs = read_training_runs(in_source(cfg.runs_dir), required);
    const std::vector<std::string> configs = run_configs(runs);
    if (std::find(configs.begin(), configs.end(), cfg.reference_config) == configs.end())
      throw InputError("learned_curl: the sweep has no runs of the reference config " + cfg.reference_config);
    const TorchTrainingLog torch = read_torch_training_log(in_source(cfg.torch_log));
    const std::vector<StudyModel> selected = select_models(cfg.models);
    const RegeneratedData data = regenerate_training_data(shipped_weights());
    const Index rows = std::min<Index>(cfg.eval_sequences, data.data.S);
    std::vector<Index> eval_rows(static_cast<size_t>(rows));
    std::iota(eval_rows.begin(), eval_rows.end(), Index(0));
    const Phase2Batch batch = data::rollout_batch(data.data, eval_rows);
    std::vector<LoadedModel> models;
    for (const auto& sm : selected) models.push_back(load_for_phase2(sm));

    OutputDir out(opt.out_dir);
    const CsvHeader header = make_header(opt, table.json());
    Summary sum;

    // ---- the data's scale: the teacher's own curl at the data's frames ----
    const std::vector<double> teacher_T = generator_norms_at_frames(
        data.data, rows, data.step, [&](const Mat<double>& z, const Mat<double>&) {
          Mat<double> F;
          data.teacher->curl(z, F);
          return F;
        });
    const double teacher_q50 = train::quantile(teacher_T, 0.5);
    sum.add("eval_sequences", rows, "sequences of the evaluation batch (the first of the default model's training data)");
    sum.add("data_fingerprint_matches", data.fingerprint_matches() ? 1 : 0,
            "1 if the regenerated data have the fingerprint the default model's weights record");
    sum.add("teacher_t_q05", train::quantile(teacher_T, 0.05), "5% quantile of the teacher's |T| over the data's frames");
    sum.add("teacher_t_q50", teacher_q50, "median of the teacher's |T| (the data's scale) over the data's frames");
    sum.add("teacher_t_q95", train::quantile(teacher_T, 0.95), "95% quantile of the teacher's |T| over the data's frames");
    sum.add("teacher_t_max", *std::max_element(teacher_T.begin(), teacher_T.end()), "largest teacher |T| at the data's frames");
    sum.add("data_scale_factor", cfg.data_scale_factor, "a median |T| within this factor of the teacher's is at the data's scale");
    sum.add("exceed_level", cfg.exceed_level, "level of |T| whose first crossing is reported");
    sum.add("gamma", data.step.gamma, "friction gamma of the configuration (the friction instrument's yardstick)");

    // ---- Part 1: the training runs ----
    const std::vector<std::string> log_cols = eval_log_columns(runs);
    std::vector<std::string> term_names;
    {
      PhiloxNoise<double> noise(opt.seed);
      LossConfig penalised;
      penalised.w_curl_size = 1;  // the term list with the optional penalty term
      const LossResult L = phase2_loss(models.front().model, data::rollout_batch(data.data, {0}), penalised, noise);
      for (const auto& [name, value] : L.terms) term_names.push_back(name);
    }
    const std::vector<std::string> loss_cols = loss_term_columns(log_cols, term_names);
    {
      std::vector<std::string> cols = {"run", "config", "seed", "step", "epoch"};
      cols.insert(cols.end(), log_cols.begin(), log_cols.end());
      CsvWriter tr(out.path("training.csv"), header, cols);
      for (const auto& r : runs)
        for (size_t i = 0; i < r.eval.rows(); ++i) {
          std::vector<Cell> row = {r.run, r.config, r.seed, r.eval.cell(i, "step"), r.eval.cell(i, "epoch")};
          for (const auto& c : log_cols) row.emplace_back(r.eval.has_column(c) ? r.eval.cell(i, c) : std::string("nan"));
          tr.row(row);
        }
      tr.close();
    }
    // The seed median of every log column per (config, step), and the seed range of median |T|.
    {
      std::vector<std::string> cols = {"config", "step", "seeds", "curl_T_q50_min", "curl_T_q50_max"};
      for (const auto& c : log_cols) cols.push_back(c);
      CsvWriter bc(out.path("training_by_config.csv"), header, cols);
      for (const auto& config : configs) {
        std::map<long, std::vector<std::pair<const TrainingRun*, size_t>>> at;
        for (const auto& r : runs)
          if (r.config == config) {
            const std::vector<double> st = r.eval.numbers("step");
            for (size_t i = 0; i < st.size(); ++i) at[long(st[i])].push_back({&r, i});
          }
        for (const auto& [step, items] : at) {
          auto values = [&](const std::string& col) {
            std::vector<double> v;
            for (const auto& [r, i] : items) {
              double x = std::nan("");
              if (r->eval.has_column(col)) parse_double(r->eval.cell(i, col), x);
              v.push_back(x);
            }
            return v;
          };
          const std::vector<double> T = values("curl_T_q50");
          std::vector<Cell> row = {config, step, items.size(), *std::min_element(T.begin(), T.end()),
                                   *std::max_element(T.begin(), T.end())};
          for (const auto& c : log_cols) row.emplace_back(median_of(values(c)));
          bc.row(row);
        }
      }
      bc.close();
    }
    std::map<std::string, MeanSpread> final_geo;
    {
      CsvWriter cs(out.path("configs.csv"), header,
                   {"config", "d_model", "rotation", "temperature", "w_curl", "seeds", "final_step", "final_T_q50_mean",
                    "final_T_q50_sd", "final_over_teacher", "max_T_q50_mean", "max_T_q50_sd", "exceed_seeds",
                    "first_exceed_step_mean", "first_exceed_step_sd", "final_geodesic_mean", "final_geodesic_sd",
                    "geodesic_cost", "geodesic_cost_relative", "at_data_scale_seeds"});
      CsvHeader th = header;
      th.extra.emplace_back("digits", "2");
      CsvWriter tab(out.path("table_configs.csv"), th,
                    {"config", "seeds", "final median |T|", "largest median |T|", "first step > 1 (seeds)",
                     "final geodesic", "geodesic cost"});
      std::map<std::string, std::vector<RunStats>> stats;
      for (const auto& r : runs) stats[r.config].push_back(run_stats(r, cfg.exceed_level));
      auto collect = [&](const std::string& config, double RunStats::* f) {
        std::vector<double> v;
        for (const auto& s : stats.at(config)) v.push_back(s.*f);
        return v;
      };
      for (const auto& config : configs) final_geo[config] = mean_spread(collect(config, &RunStats::final_geodesic));
      const MeanSpread ref_geo = final_geo.at(cfg.reference_config);
      int grow = 0;
      std::vector<std::string> at_scale;
      std::string smallest;
      double smallest_T = INFINITY;
      for (const auto& config : configs) {
        const TrainingRun& first = *std::find_if(runs.begin(), runs.end(), [&](const auto& r) { return r.config == config; });
        const auto& st = stats.at(config);
        const MeanSpread fT = mean_spread(collect(config, &RunStats::final_T)),
                         mT = mean_spread(collect(config, &RunStats::max_T)),
                         ex = mean_spread(collect(config, &RunStats::first_exceed)), geo = final_geo.at(config);
        int at_scale_seeds = 0;
        long final_step = 0;
        for (const auto& s : st) {
          at_scale_seeds += s.final_T <= cfg.data_scale_factor * teacher_q50;
          final_step = std::max(final_step, s.final_step);
        }
        const double cost = geo.mean - ref_geo.mean;
        cs.row({config, first.d_model, first.rotation, first.temperature, first.w_curl, int(st.size()), final_step,
                fT.mean, fT.sd, fT.mean / teacher_q50, mT.mean, mT.sd, ex.n, ex.mean, ex.sd, geo.mean, geo.sd, cost,
                cost / ref_geo.mean, at_scale_seeds});
        tab.row({config, int(st.size()), fT.mean, mT.mean,
                 ex.n == 0 ? std::string("never") : format_double(std::round(ex.mean)) + " (" + std::to_string(ex.n) + ")",
                 geo.mean, cost});
        const std::string k = key_of(config);
        sum.add(k + "_seeds", int(st.size()), config + ": seeds");
        sum.add(k + "_final_step", final_step, config + ": optimiser steps of the run (last eval row)");
        sum.add(k + "_final_t_median", fT.mean, config + ": final median |T|, mean over seeds", supported_digits(fT));
        sum.add(k + "_final_t_median_sd", fT.sd, config + ": final median |T|, standard deviation over seeds", 1);
        sum.add(k + "_final_over_teacher", fT.mean / teacher_q50, config + ": final median |T| over the teacher's", 2);
        sum.add(k + "_max_t_median", mT.mean, config + ": largest median |T| over training, mean over seeds",
                supported_digits(mT));
        sum.add(k + "_max_t_median_sd", mT.sd, config + ": largest median |T| over training, sd over seeds", 1);
        sum.add(k + "_exceed_seeds", ex.n, config + ": seeds whose median |T| exceeds exceed_level during training");
        sum.add(k + "_first_exceed_step", ex.mean,
                config + ": first step median |T| exceeds exceed_level, mean over the seeds that do (nan when none does)",
                supported_digits(ex));
        sum.add(k + "_final_geodesic", geo.mean, config + ": final eval geodesic loss, mean over seeds", supported_digits(geo));
        sum.add(k + "_final_geodesic_sd", geo.sd, config + ": final eval geodesic loss, sd over seeds", 1);
        sum.add(k + "_geodesic_cost", cost, config + ": final geodesic loss minus " + cfg.reference_config + "'s",
                supported_digits({cost, std::hypot(geo.sd, ref_geo.sd), std::min(geo.n, ref_geo.n)}));
        sum.add(k + "_at_data_scale_seeds", at_scale_seeds, config + ": seeds ending within data_scale_factor of the teacher's median |T|");
        if (mT.mean > cfg.data_scale_factor * teacher_q50) ++grow;
        if (at_scale_seeds == int(st.size())) at_scale.push_back(config);
        if (fT.mean < smallest_T) smallest_T = fT.mean, smallest = config;
      }
      cs.close();
      tab.close();
      std::string list;
      for (const auto& c : at_scale) list += (list.empty() ? "" : ", ") + c;
      sum.add("configs", int(configs.size()), "configs of the training sweep");
      sum.add("runs", int(runs.size()), "runs of the training sweep");
      sum.add("configs_grown", grow, "configs whose median |T| rises above data_scale_factor x the teacher's during training");
      sum.add("configs_at_data_scale", int(at_scale.size()), "configs whose every seed ends at the data's scale");
      sum.add("at_data_scale_list", list.empty() ? std::string("none") : list, "the configs at the data's scale");
      sum.add("smallest_curl_config", smallest, "the config with the smallest final median |T|");
    }

    // ---- Part 2: the models, and the loss along the curl scaling ----
    std::vector<double> grid = cfg.scales;
    grid.insert(grid.end(), cfg.small_scales.begin(), cfg.small_scales.end());
    std::sort(grid.begin(), grid.end());
    grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
    if (std::find(grid.begin(), grid.end(), 1.0) == grid.end() || std::find(grid.begin(), grid.end(), 0.0) == grid.end())
      throw InputError("learned_curl: the scale grid must hold 0 and 1");
    const size_t nv = rotations.size(), ns = grid.size(), n_items = models.size() * nv * ns;
    const std::uint64_t noise_seed = derive_seed(opt.seed, 1);
    std::vector<ScanPoint> points(n_items);
    Progress progress("learned_curl", n_items);
    distributed_for(
        n_items, opt.threads,
        [&](size_t i) {
          const size_t mi = i / (nv * ns), vi = (i / ns) % nv, si = i % ns;
          points[i] = scan_point(models[mi].model, grid[si], rotations[vi], batch, noise_seed);
          progress.advance();
        },
        [&](size_t i) { return std::tie(points[i]); });
    const std::vector<std::string> scan_terms = [&] {
      std::vector<std::string> t;
      for (const auto& [name, value] : points.front().loss.terms) t.push_back(name);
      return t;
    }();
    {
      std::vector<std::string> cols = {"model", "rotation", "s"};
      cols.insert(cols.end(), scan_terms.begin(), scan_terms.end());
      cols.push_back("curl_T2_mean");
      cols.insert(cols.end(), curl_columns.begin(), curl_columns.end());
      CsvWriter sc(out.path("scan.csv"), header, cols);
      for (size_t i = 0; i < n_items; ++i) {
        const size_t mi = i / (nv * ns), vi = (i / ns) % nv, si = i % ns;
        std::vector<Cell> row = {models[mi].info.name, to_string(rotations[vi]), grid[si]};
        for (const auto& t : scan_terms) row.emplace_back(points[i].loss.at(t));
        row.emplace_back(points[i].T2_mean);
        for (const auto& [name, value] : points[i].curl.named()) row.emplace_back(value);
        sc.row(row);
      }
      sc.close();
    }
    const size_t one = std::find(grid.begin(), grid.end(), 1.0) - grid.begin(), zero = 0;
    {
      CsvWriter mc(out.path("models.csv"), header,
                   {"model", "trained_by", "d_model", "curl_out_sigma", "data_T_q50", "data_T_max", "rotation",
                    "curl_T_q50", "curl_T_max", "curl_angle_q50", "curl_ratio_q50", "curl_ratio_min", "curl_friction_q50",
                    "curl_reflect_fraction", "geodesic", "geodesic_s0", "best_s", "geodesic_best", "total", "total_s0",
                    "best_total_s"});
      for (size_t mi = 0; mi < models.size(); ++mi) {
        const LoadedModel& lm = models[mi];
        const WorldModel<double>& m = lm.model;
        const auto& out_layer = m.params().curl_net.out;
        const double sigma = nn::spectral_sigma<double>(out_layer.weight, Vec<double>(out_layer.u.col(0)));
        const std::vector<double> data_T = generator_norms_at_frames(
            data.data, rows, reference_step_params(m), [&](const Mat<double>& z, const Mat<double>& a) { return m.curl(z, a); });
        const double dq50 = train::quantile(data_T, 0.5), dmax = *std::max_element(data_T.begin(), data_T.end());
        const std::string mk = key_of(lm.info.name);
        sum.add(mk + "_data_t_median", dq50, lm.info.name + ": median |T| at the data's frames (the PyTorch log's measure)");
        sum.add(mk + "_data_t_max", dmax, lm.info.name + ": largest |T| at the data's frames");
        sum.add(mk + "_curl_out_sigma", sigma,
                lm.info.name + ": spectral norm estimate of curl_net.out's weight (>= 1: the cap binds, so scaling it would not scale F)");
        for (size_t vi = 0; vi < nv; ++vi) {
          const ScanPoint* P = &points[(mi * nv + vi) * ns];
          size_t best = 0, best_total = 0, peak = 0;
          for (size_t si = 0; si < ns; ++si) {
            if (P[si].loss.at("geodesic") < P[best].loss.at("geodesic")) best = si;
            if (P[si].loss.at("geodesic") > P[peak].loss.at("geodesic")) peak = si;
            if (P[si].loss.total() < P[best_total].loss.total()) best_total = si;
          }
          const ScanPoint& o = P[one];
          mc.row({lm.info.name, lm.info.trained_by, m.config().d_model, sigma, dq50, dmax, to_string(rotations[vi]),
                  o.curl.T_q50, o.curl.T_max, o.curl.angle_q50, o.curl.ratio_q50, o.curl.ratio_min, o.curl.friction_q50,
                  o.curl.reflect_fraction, o.loss.at("geodesic"), P[zero].loss.at("geodesic"), grid[best],
                  P[best].loss.at("geodesic"), o.loss.total(), P[zero].loss.total(), grid[best_total]});
          const std::string k = mk + "_" + key_of(to_string(rotations[vi]));
          const std::string d = lm.info.name + ", " + to_string(rotations[vi]) + ": ";
          sum.add(k + "_t_median", o.curl.T_q50, d + "median |T| of the R sub-steps of its rollouts");
          sum.add(k + "_t_max", o.curl.T_max, d + "largest |T| of the R sub-steps");
          sum.add(k + "_angle_median", o.curl.angle_q50, d + "median angle the R sub-step turns p by (rad)");
          sum.add(k + "_angle_max", o.curl.angle_max, d + "largest angle the R sub-step turns p by (rad)");
          sum.add(k + "_ratio_median", o.curl.ratio_q50, d + "median |p+|/|p-| across the R sub-step");
          sum.add(k + "_ratio_min", o.curl.ratio_min, d + "smallest |p+|/|p-| across the R sub-step");
          sum.add(k + "_friction_median", o.curl.friction_q50, d + "median friction -ln(ratio)/tau the rotation causes");
          sum.add(k + "_friction_over_gamma", o.curl.friction_q50 / data.step.gamma, d + "median rotation friction over gamma");
          sum.add(k + "_reflect_fraction", o.curl.reflect_fraction, d + "fraction of R sub-steps that turn p by more than 90 degrees");
          sum.add(k + "_geodesic", o.loss.at("geodesic"), d + "geodesic loss at s = 1 (the model as trained)", 4);
          sum.add(k + "_geodesic_s_zero", P[zero].loss.at("geodesic"), d + "geodesic loss with the curl switched off (s = 0)", 4);
          sum.add(k + "_curl_gain", P[zero].loss.at("geodesic") - o.loss.at("geodesic"),
                  d + "geodesic loss at s = 0 minus at s = 1 (> 0: the objective rewards the learned curl)");
          sum.add(k + "_best_s", grid[best], d + "scale s of the grid with the smallest geodesic loss");
          sum.add(k + "_geodesic_best", P[best].loss.at("geodesic"), d + "smallest geodesic loss on the scale grid", 4);
          // The worst point of the scan: where the curl is neither negligible nor in the map's large-|T| limit.
          sum.add(k + "_peak_s", grid[peak], d + "scale s of the grid with the largest geodesic loss");
          sum.add(k + "_geodesic_peak", P[peak].loss.at("geodesic"), d + "largest geodesic loss on the scale grid", 4);
          sum.add(k + "_peak_t_median", P[peak].curl.T_q50, d + "median |T| at the scale of the largest geodesic loss");
          sum.add(k + "_total_gain", P[zero].loss.total() - o.loss.total(), d + "total loss at s = 0 minus at s = 1");
          sum.add(k + "_best_total_s", grid[best_total], d + "scale s of the grid with the smallest total loss");
        }
      }
      mc.close();
    }

    // ---- the PyTorch-trained model against cwm's own training at its step count ----
    const long compare_step = torch.curl.back().step;
    const auto cmp_runs = [&] {
      std::vector<const TrainingRun*> v;
      for (const auto& r : runs)
        if (r.config == cfg.compare_config) v.push_back(&r);
      return v;
    }();
    sum.add("compare_step", compare_step, "optimiser steps of the PyTorch run (its log's last |T| line)");
    sum.add("torch_log_t_median", torch.curl.back().T_median, "the PyTorch log's median |T| at the data's frames at compare_step");
    sum.add("torch_log_t_max", torch.curl.back().T_max, "the PyTorch log's largest |T| at the data's frames at compare_step");
    {
      const double peak = std::max_element(torch.curl.begin(), torch.curl.end(), [](const auto& a, const auto& b) {
                            return a.T_median < b.T_median;
                          })->T_median;
      sum.add("torch_log_t_median_peak", peak, "the PyTorch log's largest median |T| over its run");
      CsvWriter tl(out.path("torch_log.csv"), header, {"step", "T_median", "T_max"});
      for (const auto& e : torch.curl) tl.row({e.step, e.T_median, e.T_max});
      tl.close();
    }
    if (!cmp_runs.empty()) {
      std::vector<double> q50, qmax, peak, loss_epoch;
      long steps_per_epoch = 0;
      for (const TrainingRun* r : cmp_runs) {
        const size_t i = eval_row_at(*r, compare_step);
        double v = 0;
        parse_double(r->eval.cell(i, "curl_T_q50"), v), q50.push_back(v);
        parse_double(r->eval.cell(i, "curl_T_max"), v), qmax.push_back(v);
        const std::vector<double> st = r->eval.numbers("step"), T = r->eval.numbers("curl_T_q50");
        double pk = 0;
        for (size_t j = 0; j < st.size() && st[j] <= double(compare_step); ++j) pk = std::max(pk, T[j]);
        peak.push_back(pk);
        steps_per_epoch = r->steps / r->epochs;
        const CsvTable at = r->train.where("steps", std::to_string(compare_step));
        if (at.rows() == 1 && at.has_column("train_total")) loss_epoch.push_back(at.numbers("train_total").at(0));
      }
      const MeanSpread m50 = mean_spread(q50), mmax = mean_spread(qmax), mpk = mean_spread(peak);
      sum.add("cwm_compare_seeds", int(cmp_runs.size()), cfg.compare_config + ": seeds compared with the PyTorch run");
      sum.add("cwm_compare_t_median", m50.mean, cfg.compare_config + ": median |T| of the rollout at compare_step, mean over seeds",
              supported_digits(m50));
      sum.add("cwm_compare_t_median_sd", m50.sd, cfg.compare_config + ": sd over seeds of that median", 1);
      sum.add("cwm_compare_t_max", mmax.mean, cfg.compare_config + ": largest |T| at compare_step, mean over seeds",
              supported_digits(mmax));
      sum.add("cwm_compare_t_median_peak", mpk.mean, cfg.compare_config + ": largest median |T| up to compare_step, mean over seeds",
              supported_digits(mpk));
      if (!loss_epoch.empty()) {
        const MeanSpread ml = mean_spread(loss_epoch);
        double torch_loss = 0;
        int n = 0;
        for (const auto& e : torch.loss)
          if (e.step >= compare_step - steps_per_epoch && e.step < compare_step) torch_loss += e.loss, ++n;
        sum.add("cwm_compare_train_loss", ml.mean, cfg.compare_config + ": mean training loss of the epoch ending at compare_step",
                supported_digits(ml));
        if (n > 0)
          sum.add("torch_log_train_loss", torch_loss / n, "the PyTorch log's mean logged mini-batch loss over the same epoch");
      }
    }

    sum.write(out, header);

    // ---- figures, from the staged CSVs ----
    const fs::path bc = out.path("training_by_config.csv"), tr = out.path("training.csv"), sc = out.path("scan.csv");
    const ReferenceSlope teacher_line{0, 1, teacher_q50, "teacher (data) median |T|"};
    {
      Figure f = by_step("median |T| of the R sub-steps during training (seed median)", "median |T|_F", true);
      for (const auto& c : configs) f.series.push_back({bc, "step", "curl_T_q50", {{"config", c}}, "", c, Style::lines});
      f.slopes.push_back(teacher_line);
      render(f, out.path("curl_median_vs_step"));
    }
    for (const auto& c : configs) {
      Figure f = by_step(c + ": median |T| of every seed", "median |T|_F", true);
      for (const auto& r : runs)
        if (r.config == c) f.series.push_back({tr, "step", "curl_T_q50", {{"run", r.run}}, "", r.run, Style::lines});
      f.slopes.push_back(teacher_line);
      render(f, out.path("curl_median_" + key_of(c)));
    }
    {
      Figure f = by_step("median angle the R sub-step turns p by (seed median)", "angle [rad]", true);
      for (const auto& c : configs) f.series.push_back({bc, "step", "curl_angle_q50", {{"config", c}}, "", c, Style::lines});
      render(f, out.path("angle_vs_step"));
    }
    {
      Figure f = by_step("smallest |p+|/|p-| across the R sub-step (seed median)", "|p+| / |p-|", false);
      for (const auto& c : configs) f.series.push_back({bc, "step", "curl_ratio_min", {{"config", c}}, "", c, Style::lines});
      f.key = "bottom left";
      render(f, out.path("ratio_vs_step"));
    }
    {
      Figure f = by_step("friction the rotation causes, 95% quantile (seed median), against gamma", "-ln(|p+|/|p-|) / tau", false);
      for (const auto& c : configs) f.series.push_back({bc, "step", "curl_friction_q95", {{"config", c}}, "", c, Style::lines});
      f.slopes.push_back({0, 1, data.step.gamma, "gamma"});
      render(f, out.path("friction_vs_step"));
    }
    {
      Figure f = by_step("geodesic loss on the evaluation subset (seed median)", "geodesic loss", false);
      for (const auto& c : configs) f.series.push_back({bc, "step", "eval_geodesic", {{"config", c}}, "", c, Style::lines});
      f.key = "top right";
      render(f, out.path("geodesic_vs_step"));
    }
    for (const auto& c : configs) {
      Figure f = by_step(c + ": loss terms on the evaluation subset (seed median)", "loss term", true);
      const CsvTable t = CsvTable::read(bc).where("config", c);
      for (const auto& col : loss_cols) {
        const std::vector<double> v = t.numbers(col);
        if (plottable_on_log_axis(v))
          f.series.push_back({bc, "step", col, {{"config", c}}, "", col.substr(5), Style::lines});
      }
      f.key = "outside right";
      render(f, out.path("loss_terms_" + key_of(c)));
    }
    if (!cmp_runs.empty()) {
      Figure f = by_step("d_model 32: cwm's runs (rollout median |T|) and the PyTorch run (data frames)", "median |T|_F", true);
      for (const TrainingRun* r : cmp_runs)
        f.series.push_back({tr, "step", "curl_T_q50", {{"run", r->run}}, "", "cwm " + r->run, Style::lines});
      f.series.push_back({out.path("torch_log.csv"), "step", "T_median", {}, "", "PyTorch (torch-d32.train.log)", Style::linespoints});
      f.x.max = double(compare_step);
      render(f, out.path("torch_vs_cwm_d32"));
    }
    for (const auto& lm : models) {
      const std::string mk = key_of(lm.info.name);
      Figure g;
      g.title = lm.info.name + ": geodesic loss with the curl scaled by s";
      g.x = {"scale s of the curl head's output (1: as trained)", "", false, {}, {}};
      g.y = {"geodesic loss", "", false, {}, {}};
      for (RotationVariant v : rotations)
        g.series.push_back({sc, "s", "geodesic", {{"model", lm.info.name}, {"rotation", to_string(v)}}, "", to_string(v),
                            Style::linespoints});
      render(g, out.path("scan_geodesic_" + mk));
      g.title = lm.info.name + ": geodesic loss with the curl scaled by s (s > 0, log scale)";
      g.x.log = true;  // gnuplot leaves out the s = 0 rows on a log axis
      render(g, out.path("scan_geodesic_log_" + mk));
      Figure t;
      t.title = lm.info.name + ": Phase-2 loss terms with the curl scaled by s (boris-reference)";
      t.x = g.x;
      t.y = {"loss term", "", true, {}, {}};
      const CsvTable st = CsvTable::read(sc).where("model", lm.info.name).where("rotation", "boris-reference");
      for (const auto& term : scan_terms) {
        const std::vector<double> v = st.numbers(term);
        if (plottable_on_log_axis(v))
          t.series.push_back({sc, "s", term, {{"model", lm.info.name}, {"rotation", "boris-reference"}}, "", term,
                              Style::linespoints});
      }
      t.key = "outside right";
      render(t, out.path("scan_terms_" + mk));
      Figure k;
      k.title = lm.info.name + ": what the R sub-step does as the curl is scaled (median over sub-steps)";
      k.x = g.x;
      k.y = {"median angle [rad], median |p+|/|p-|", "", false, {}, {}};
      for (RotationVariant v : rotations) {
        k.series.push_back({sc, "s", "curl_angle_q50", {{"model", lm.info.name}, {"rotation", to_string(v)}}, "",
                            "angle, " + to_string(v), Style::linespoints});
        k.series.push_back({sc, "s", "curl_ratio_q50", {{"model", lm.info.name}, {"rotation", to_string(v)}}, "",
                            "ratio, " + to_string(v), Style::lines});
      }
      k.key = "outside right";
      render(k, out.path("scan_rotation_" + mk));
    }
    for (const auto& name : out.commit()) std::cout << (opt.out_dir / name).string() << '\n';
  });
}
