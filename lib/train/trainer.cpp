#include "train/trainer.hpp"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "grad/gradients.hpp"
#include "grad/segment_tape.hpp"
#include "integrators/substeps/variant_names.hpp"
#include "random/noise.hpp"
#include "losses/diffusion.hpp"
#include "losses/phase2.hpp"
#include "model/world_model.hpp"
#include "train/batch_order.hpp"
#include "train/checkpoint.hpp"
#include "train/eval_log.hpp"
#include "train/progress_bar.hpp"
#include "train/training_log.hpp"
#include "io/json_excerpt.hpp"

namespace cwm::train {

TrainMode parse_train_mode(const std::string& s) {
  if (s == "rollout") return TrainMode::Rollout;
  if (s == "diffusion") return TrainMode::Diffusion;
  throw InputError("unknown training mode '" + s + "' (known: rollout, diffusion)");
}
const char* train_mode_name(TrainMode m) { return m == TrainMode::Rollout ? "rollout" : "diffusion"; }

namespace {

// The loss terms each mode's CSV records (the names of loss.phase2.* / loss.diffusion.* plus
// the diffusion loss's diagnostics).
const std::vector<std::string>& train_terms(TrainMode m) {
  static const std::vector<std::string> rollout = {"total", "geodesic", "chart_transition", "momentum_reg",
                                                   "energy_conservation", "hodge", "screened_poisson"};
  static const std::vector<std::string> diffusion = {
      "total",         "position",       "endpoint",      "momentum_target", "hodge_perp",
      "energy_conservation", "chart_transition", "geo_miss", "chart_accuracy", "hodge_cons",
      "hodge_sol",     "hodge_harm",     "mean_momentum", "mean_phi_eff",    "same_chart_frac"};
  return m == TrainMode::Rollout ? rollout : diffusion;
}

// The terms of a run: the mode's, plus the curl-size penalty when it is on.
std::vector<std::string> train_terms(const TrainOptions& o) {
  std::vector<std::string> t = train_terms(o.mode);
  if (o.mode == TrainMode::Rollout && o.loss.w_curl_size > 0) t.push_back("curl_size");
  return t;
}

void check_options(const TrainOptions& o, const data::LatentDataset& ds) {
  if (o.epochs < 1) throw InputError("--epochs must be >= 1");
  if (o.batch < 1) throw InputError("--batch must be >= 1");
  if (o.eval_sequences < 1) throw InputError("the evaluation subset needs at least one sequence");
  if (o.mode == TrainMode::Rollout && ds.T < 2) throw InputError("rollout training needs sequences of length >= 2");
  if (o.eval_every != 0 || !o.eval_log_path.empty()) {
    if (o.eval_every < 1) throw InputError("--eval-every must be >= 1 (got " + std::to_string(o.eval_every) + ")");
    if (o.eval_log_path.empty()) throw InputError("--eval-every needs an evaluation log file (--eval-log)");
    if (o.mode != TrainMode::Rollout) throw InputError("the evaluation log measures the Phase-2 rollout: it needs --mode rollout");
  }
  if (o.mode != TrainMode::Rollout && o.rotation != RotationVariant::BorisReference)
    throw InputError("--rotation " + to_string(o.rotation) + " applies to the rollout mode only");
  if (o.mode != TrainMode::Rollout && o.loss.w_curl_size > 0)
    throw InputError("loss_config: \"w_curl_size\" applies to the rollout mode only");
  grad::parse_trainable_rotation(to_string(o.rotation));  // InputError for a variant without a reverse pass
  if (o.mode != TrainMode::Rollout && o.reduction != GradientReduction::Batched)
    throw InputError(std::string("--reduction ") + gradient_reduction_name(o.reduction) + " applies to the rollout mode only");
  if (o.shard.size > 1 && o.reduction != GradientReduction::PerSample)
    throw InputError("training on " + std::to_string(o.shard.size) +
                     " ranks needs --reduction per-sample (the batched reduction's bits depend on the split)");
}

// Identity keys written only when they differ from the reference's, with the value an absent
// key stands for (so checkpoints of reference runs made before the key existed still resume).
const std::map<std::string, nlohmann::json>& optional_identity_defaults() {
  static const std::map<std::string, nlohmann::json> d = {{"rotation", to_string(RotationVariant::BorisReference)},
                                                          {"reduction", gradient_reduction_name(GradientReduction::Batched)}};
  return d;
}

nlohmann::json run_identity(const TrainOptions& o, const data::LatentDataset& ds) {
  nlohmann::json j = {{"mode", train_mode_name(o.mode)},
                      {"batch", o.batch},
                      {"seed", o.seed},
                      {"eval_sequences", o.eval_sequences},
                      {"loss_config", to_json(o.loss)},
                      {"data_fingerprint", dataset_fingerprint(ds)}};
  if (o.rotation != RotationVariant::BorisReference) j["rotation"] = to_string(o.rotation);
  if (o.reduction != GradientReduction::Batched) j["reduction"] = gradient_reduction_name(o.reduction);
  return j;
}

// A run-identity value, an absent optional key standing for its default.
nlohmann::json identity_value(const nlohmann::json& run, const std::string& key) {
  if (run.contains(key)) return run[key];
  const auto it = optional_identity_defaults().find(key);
  return it != optional_identity_defaults().end() ? it->second : nlohmann::json();
}

ModelConfig phase2_config(ModelConfig c) {
  c.use_jump = false;  // design §8: no jumps in Phase 2
  return c;
}

// One run in progress.
struct Session {
  const ModelConfig& saved_config;  // what the weights are saved with
  const data::LatentDataset& ds;
  const TrainOptions& o;
  WorldModel<double> model;
  Adam adam;
  TrainState state;
  Phase2Batch eval_batch;

  Session(const ModelConfig& c, WorldModelParams<double> w, const data::LatentDataset& d, const TrainOptions& opts)
      : saved_config(c), ds(d), o(opts), model(phase2_config(c), std::move(w)), adam(c, model.params(), opts.adam) {
    std::vector<Index> rows;
    for (Index s = 0; s < std::min(ds.S, o.eval_sequences); ++s) rows.push_back(s);
    eval_batch = data::rollout_batch(ds, rows);
  }
};

std::string short_number(double x) {
  std::ostringstream s;
  s << std::setprecision(4) << x;
  return s.str();
}

void print_epoch(std::ostream& out, const EpochRecord& r, int epochs, const TrainOptions& o) {
  out << "epoch " << r.epoch << "/" << epochs << "  loss " << short_number(r.train.at("total")) << " (";
  bool first = true;
  for (const std::string& t : train_terms(o)) {
    if (t == "total") continue;
    out << (first ? "" : " ") << t << " " << short_number(r.train.at(t));
    first = false;
  }
  out << ")  |g| " << short_number(r.grad_norm) << "  eval:";
  for (const auto& [name, v] : r.eval.named()) out << " " << name << " " << short_number(v);
  out << "  " << short_number(r.seconds) << " s\n" << std::flush;
}

std::vector<double> log_row(const EpochRecord& r, const TrainOptions& o) {
  std::vector<double> row = {double(r.epoch), r.seconds, double(r.steps), o.adam.lr, r.grad_norm, r.clipped_fraction};
  for (const std::string& t : train_terms(o)) row.push_back(r.train.at(t));
  for (const auto& [name, v] : r.eval.named()) row.push_back(v);
  return row;
}

double term_of(const LossResult& L, const std::string& name) {
  const auto it = L.terms.find(name);
  if (it == L.terms.end()) throw std::logic_error("the loss reports no term '" + name + "'");
  return it->second;
}

std::optional<EvalLog> open_eval_log(const Session& s) {
  const TrainOptions& o = s.o;
  if (o.eval_log_path.empty() || o.shard.rank != 0) return std::nullopt;
  EvalLogSettings e;
  e.every = o.eval_every, e.path = o.eval_log_path, e.seed = o.seed, e.loss = o.loss;
  e.terms = train_terms(o);
  e.rotation = o.rotation;
  e.steps_per_epoch = (s.ds.S + o.batch - 1) / o.batch;
  e.provenance = {{"log", "cwm train evaluation"},
                  {"run", s.state.run.dump()},
                  {"eval_every", std::to_string(o.eval_every)},
                  {"eval_noise", "PhiloxNoise(seed ^ 0x6576616c75617465), restarted for every row"},
                  {"steps_per_epoch", std::to_string(e.steps_per_epoch)}};
  e.provenance.insert(e.provenance.end(), o.eval_log_provenance.begin(), o.eval_log_provenance.end());
  return EvalLog(std::move(e), long(s.adam.steps()));
}

TrainResult run(Session& s, std::ostream* out) {
  const TrainOptions& o = s.o;
  const data::LatentDataset& ds = s.ds;
  const bool writer = o.shard.rank == 0;  // the other ranks compute the same weights and write nothing
  if (!writer) out = nullptr;
  TrainResult result;
  std::optional<EvalLog> eval_log = open_eval_log(s);
  std::optional<TrainingLog> log;
  try {
    if (!o.log_path.empty() && writer)
      log = s.state.epochs_done == 0 ? TrainingLog::create(o.log_path, log_columns(o))
                                     : TrainingLog::resume(o.log_path, log_columns(o), s.state.epochs_done);
  } catch (...) {
    if (eval_log) eval_log->discard_if_fresh();  // no partial output when the run cannot start
    throw;
  }
  ProgressBar bar(o.progress && writer);
  Gradients grad(s.model.config(), s.model.params());
  if (s.state.epochs_done == 0) {
    // Epoch 0: the instruments of the initial model (centers bound), the reference point of the
    // run; no loss terms yet (NaN in the log).
    PhiloxNoise<double> eval_noise(o.seed ^ kEvalNoiseKey);
    result.initial = evaluate_instruments(s.model, s.eval_batch, eval_noise, o.rotation);
    if (log) {
      std::vector<double> row(log->columns().size(), std::numeric_limits<double>::quiet_NaN());
      row[0] = 0, row[1] = 0, row[2] = 0, row[3] = o.adam.lr;
      const auto named = result.initial->named();
      for (size_t i = 0; i < named.size(); ++i) row[row.size() - named.size() + i] = named[i].second;
      log->append(row);
    }
    if (out) {
      *out << "epoch 0/" << o.epochs << "  initial model  eval:";
      for (const auto& [name, v] : result.initial->named()) *out << " " << name << " " << short_number(v);
      *out << "\n" << std::flush;
    }
    if (eval_log) eval_log->record_unless_done(0, s.model, s.eval_batch);
  }
  // One bar over the whole run (its ETA is the run's), erased while an epoch's line is printed.
  const int first_epoch = s.state.epochs_done + 1;
  bar.start("training", long(o.epochs - s.state.epochs_done) * long((ds.S + o.batch - 1) / o.batch));
  for (int epoch = first_epoch; epoch <= o.epochs; ++epoch) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto batches = mini_batches(epoch_permutation(o.seed, std::uint64_t(epoch), ds.S), o.batch);
    EpochRecord rec;
    rec.epoch = epoch;
    for (const std::string& t : train_terms(o)) rec.train[t] = 0;
    double weight = 0;
    long clipped = 0;
    PhiloxNoise<double> noise(o.seed, s.state.noise_calls);
    for (size_t bi = 0; bi < batches.size(); ++bi) {
      const std::vector<Index>& rows = batches[bi];
      LossResult L;
      if (o.mode == TrainMode::Rollout && o.reduction == GradientReduction::PerSample) {
        PhiloxStream stream{o.seed, noise.calls()};
        L = phase2_loss_and_grad_per_sample(s.model, data::rollout_batch(ds, rows), o.loss, stream, &grad, SpectralMode::Train,
                                            o.rotation, o.shard);
        noise = PhiloxNoise<double>(o.seed, stream.call);
      } else if (o.mode == TrainMode::Rollout) {
        L = phase2_loss_and_grad(s.model, data::rollout_batch(ds, rows), o.loss, noise, &grad, SpectralMode::Train, o.rotation);
      } else {
        L = diffusion_loss_and_grad(s.model, data::diffusion_batch(ds, rows), o.loss, &grad, SpectralMode::Train);
      }
      const double total = term_of(L, "total");
      if (!std::isfinite(total))
        throw std::runtime_error("epoch " + std::to_string(epoch) + " batch " + std::to_string(bi + 1) +
                                 ": non-finite loss (total = " + std::to_string(total) + "); the last checkpoint is epoch " +
                                 std::to_string(s.state.epochs_done));
      StepReport step;
      try {
        step = s.adam.step(s.model.mutable_params(), grad);
      } catch (const std::runtime_error& e) {
        throw std::runtime_error("epoch " + std::to_string(epoch) + " batch " + std::to_string(bi + 1) + ": " + e.what() +
                                 "; the last checkpoint is epoch " + std::to_string(s.state.epochs_done));
      }
      s.model.prepare();
      if (eval_log) eval_log->after_step(long(s.adam.steps()), s.model, s.eval_batch);
      const double w = double(rows.size());
      for (const std::string& t : train_terms(o)) rec.train[t] += w * term_of(L, t);
      weight += w;
      rec.grad_norm += step.grad_norm;
      clipped += step.clip_scale < 1.0;
      bar.update(long(epoch - first_epoch) * long(batches.size()) + long(bi + 1),
                 "epoch " + std::to_string(epoch) + "/" + std::to_string(o.epochs) + " loss " + short_number(total));
    }
    bar.finish();
    for (auto& [t, v] : rec.train) v /= weight;
    rec.grad_norm /= double(batches.size());
    rec.clipped_fraction = double(clipped) / double(batches.size());
    rec.steps = s.adam.steps();
    s.state.noise_calls = noise.calls();
    s.state.epochs_done = epoch;
    PhiloxNoise<double> eval_noise(o.seed ^ kEvalNoiseKey);
    rec.eval = evaluate_instruments(s.model, s.eval_batch, eval_noise, o.rotation);
    // A step can throw the weights out to where they overflow while the loss it came from was
    // finite (a huge learning rate); the evaluation after the epoch is the first to see it. Such
    // weights are neither logged nor checkpointed, so the last checkpoint stays the last good one.
    if (!std::isfinite(rec.eval.geodesic) || !std::isfinite(rec.eval.geo_miss))
      throw std::runtime_error("epoch " + std::to_string(epoch) + ": the weights after this epoch give a non-finite evaluation "
                               "(eval_geodesic = " + std::to_string(rec.eval.geodesic) + "); the last checkpoint is epoch " +
                               std::to_string(epoch - 1));
    rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    WorldModelParams<double> w = s.model.params();
    // The log row before the checkpoint: a run killed between the two leaves a row that the
    // resumed run drops (its epoch is beyond the checkpoint's) and writes again; the other order
    // would leave the epoch's row missing for good.
    if (log) log->append(log_row(rec, o));
    if (!o.checkpoint_path.empty() && writer) save_checkpoint(o.checkpoint_path, w, s.saved_config, s.adam, s.state);
    if (out) print_epoch(*out, rec, o.epochs, o);
    result.epochs.push_back(std::move(rec));
  }
  if (eval_log) eval_log->record_unless_done(long(s.adam.steps()), s.model, s.eval_batch);
  result.params = s.model.params();
  return result;
}

}  // namespace

namespace {
std::vector<std::string> log_columns_of(const std::vector<std::string>& terms) {
  std::vector<std::string> c = {"epoch", "seconds", "steps", "lr", "grad_norm", "clipped_fraction"};
  for (const std::string& t : terms) c.push_back("train_" + t);
  for (const auto& [name, v] : Instruments{}.named()) c.push_back("eval_" + name);
  return c;
}
}  // namespace

std::vector<std::string> log_columns(TrainMode mode) { return log_columns_of(train_terms(mode)); }
std::vector<std::string> log_columns(const TrainOptions& o) { return log_columns_of(train_terms(o)); }

TrainResult train_world_model(const ModelConfig& c, WorldModelParams<double> init, const data::LatentDataset& ds,
                              const TrainOptions& o, std::ostream* out) {
  check_options(o, ds);
  data::check_dataset_matches(ds, c, "training data");
  Session s(c, std::move(init), ds, o);
  s.model.bind_chart_centers(ds.chart_centers);
  s.adam.freeze_chart_centers();
  s.state.run = run_identity(o, ds);
  return run(s, out);
}

TrainResult resume_training(const std::string& checkpoint, const ModelConfig& c, const data::LatentDataset& ds,
                            const TrainOptions& o, std::ostream* out) {
  check_options(o, ds);
  data::check_dataset_matches(ds, c, "training data");
  Checkpoint k = load_checkpoint(checkpoint);
  if (to_json(k.config) != to_json(c))
    throw InputError(checkpoint + ": the checkpoint's model configuration " + to_json_text(k.config) + " differs from --config's");
  const nlohmann::json mine = run_identity(o, ds);
  std::vector<std::string> keys;
  for (const auto& [key, value] : mine.items()) keys.push_back(key);
  for (const auto& [key, value] : optional_identity_defaults())
    if (!mine.contains(key)) keys.push_back(key);
  for (const std::string& key : keys) {
    const nlohmann::json theirs = identity_value(k.state.run, key), value = identity_value(mine, key);
    if (theirs != value)
      throw InputError(checkpoint + ": the checkpoint was made with " + key + " = " + (theirs.is_null() ? "?" : io::json_quote(theirs)) +
                       ", this run has " + value.dump());
  }
  if (k.state.epochs_done > o.epochs)
    throw InputError(checkpoint + ": the checkpoint is at epoch " + std::to_string(k.state.epochs_done) + ", beyond --epochs " +
                     std::to_string(o.epochs));
  Session s(c, std::move(k.params), ds, o);
  s.adam.load(k.file, kOptimizerPrefix);
  s.state = k.state;
  return run(s, out);
}

}  // namespace cwm::train
