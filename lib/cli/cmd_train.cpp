// cwm train: Phase-2 training of the world model on latent sequences (train/trainer.hpp).
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/load_model.hpp"
#include "data/latent_dataset.hpp"
#include "distributed/communicator.hpp"
#include "grad/segment_tape.hpp"
#include "integrators/substeps/variant_names.hpp"
#include "losses/loss_config.hpp"
#include "model/model_io.hpp"
#include "train/checkpoint.hpp"
#include "train/progress_bar.hpp"
#include "train/trainer.hpp"

namespace cwm::cli {

namespace {

std::string stem_of(const std::string& path) {
  const std::string ext = ".safetensors";
  if (path.size() > ext.size() && path.compare(path.size() - ext.size(), ext.size(), ext) == 0)
    return path.substr(0, path.size() - ext.size());
  return path;
}

struct Opts {  // the command line of cwm train
  std::string data, config, init, out, resume, checkpoint, log, eval_log, loss_config, reference_version, mode = "rollout",
              rotation = "boris-reference", reduction = "batched";
  int epochs = 0, eval_every = 0;
  Index batch = 32;
  double lr = 1e-3, clip = 1.0;
  uint64_t seed = 0;
  Index eval_sequences = 256;
  bool no_progress = false, quiet = false;
};

// This process's share of every mini-batch: its MPI rank (one rank without mpirun or without MPI).
Shard rank_shard() {
  Shard s;
  s.rank = dist::rank(), s.size = dist::size();
  s.allgather = [](std::span<const double> mine) { return dist::allgather(mine); };
  return s;
}

int train(const Opts& o, bool eval_every_given);

std::function<int()> add_train(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  auto* s = app.add_subcommand("train", "Phase-2 training of the world model (rollout or geodesic-diffusion loss)");
  s->add_option("--data", o->data, "training data: z_all [S,T,D], rw_all [S,T,K], K_all [S,T] I64, actions [S,T,A], chart_centers [K,D]")
      ->required();
  s->add_option("--config", o->config,
                "model configuration JSON file (control_dim: a 49f8c782 model; risk_metric_alpha: the risk metric)")
      ->required();
  add_reference_version_option(s, o->reference_version);
  s->add_option("--init", o->init, "initial weights (default: fresh initialisation from --seed)");
  s->add_option("--epochs", o->epochs, "total number of epochs")->required();
  s->add_option("--batch", o->batch, "mini-batch size (sequences)")->capture_default_str();
  s->add_option("--lr", o->lr, "Adam learning rate (chart centers: 0.1x, frozen in Phase 2)")->capture_default_str();
  s->add_option("--mode", o->mode, "loss: rollout (Phase-2 rollout loss) or diffusion (geodesic diffusion)")
      ->check(CLI::IsMember({"rollout", "diffusion"}))
      ->capture_default_str();
  s->add_option("--rotation", o->rotation,
                 "rotation variant of the R sub-step in training (rollout mode): boris-reference (the reference's), cayley, exp")
      ->capture_default_str();
  s->add_option("--reduction", o->reduction,
                 "gradient reduction (rollout mode): batched (one taped rollout of the mini-batch, the default) or per-sample "
                 "(one per sample, added in batch order: the same weights on any number of ranks)")
      ->capture_default_str();
  s->add_option("--seed", o->seed, "seed of the initialisation, the batch order and the thermostat draws")->capture_default_str();
  s->add_option("--out", o->out, "trained weights (safetensors state dict with __metadata__.config)")->required();
  s->add_option("--resume", o->resume, "continue exactly from a checkpoint of this run");
  s->add_option("--checkpoint", o->checkpoint, "checkpoint written every epoch (default: <out stem>.ckpt.safetensors)");
  s->add_option("--log", o->log, "per-epoch CSV (default: <out stem>.train.csv)");
  s->add_option("--loss-config", o->loss_config, "loss weights JSON (default: the reference's)");
  s->add_option("--clip", o->clip, "gradient-norm clipping threshold (0: none)")->capture_default_str();
  s->add_option("--eval-sequences", o->eval_sequences, "sequences in the per-epoch instrument subset")->capture_default_str();
  auto* eval_every = s->add_option("--eval-every", o->eval_every,
                                   "evaluation log: loss terms, instruments and curl instruments on the instrument subset "
                                   "at step 0, every N optimiser steps and the last step (rollout mode)");
  s->add_option("--eval-log", o->eval_log, "evaluation log CSV (default with --eval-every: <out stem>.eval.csv)");
  s->add_flag("--no-progress", o->no_progress, "never draw the progress bar");
  s->add_flag("--quiet", o->quiet, "no per-epoch lines on stdout");
  return [o, eval_every] {
    // Under mpirun every rank trains the same weights on its block of each mini-batch; rank 0
    // alone writes (train/trainer.hpp). A Session made before this one (in main) makes it a no-op.
    int no_argc = 0;
    char** no_argv = nullptr;
    const dist::Session mpi(no_argc, no_argv);
    if (dist::size() == 1) return train(*o, eval_every->count() > 0);
    try {
      return train(*o, eval_every->count() > 0);
    } catch (const std::exception& e) {
      // An error seen by one rank only (rank 0 cannot write its log, say) would leave the others
      // waiting in an exchange: end them all.
      std::cerr << "cwm: " << (dynamic_cast<const InputError*>(&e) ? "" : "error: ") << "rank " << dist::rank() << ": " << e.what() << "\n";
      dist::abort_all(1);
    }
  };
}

int train(const Opts& o, bool eval_every_given) {
  if (!o.resume.empty() && !o.init.empty()) throw InputError("--resume and --init are exclusive (a checkpoint holds the weights)");
  if (!o.eval_log.empty() && !eval_every_given) throw InputError("--eval-log needs --eval-every N");
  ModelConfig c = config_for_new_model(o.config, o.reference_version);
  train::TrainOptions t;
  t.mode = train::parse_train_mode(o.mode);
  t.rotation = grad::parse_trainable_rotation(o.rotation);
  t.reduction = parse_gradient_reduction(o.reduction);
  t.shard = rank_shard();
  t.epochs = o.epochs;
  t.batch = o.batch;
  t.seed = o.seed;
  t.adam.lr = o.lr;
  t.adam.max_grad_norm = o.clip;
  t.eval_sequences = o.eval_sequences;
  if (!o.loss_config.empty()) t.loss = parse_loss_config_text(read_text_file(o.loss_config), o.loss_config);
  const std::string stem = stem_of(o.out);
  t.checkpoint_path = o.checkpoint.empty() ? stem + ".ckpt.safetensors" : o.checkpoint;
  t.log_path = o.log.empty() ? stem + ".train.csv" : o.log;
  if (eval_every_given) {
    t.eval_every = o.eval_every;
    t.eval_log_path = o.eval_log.empty() ? stem + ".eval.csv" : o.eval_log;
    t.eval_log_provenance = {{"cwm", CWM_VERSION}, {"config", to_json_text(c)}};
  }
  t.progress = !o.no_progress && train::stderr_is_terminal();
  // Everything is validated before the first step: data, shapes against the model, options.
  const data::LatentDataset ds = data::read_latent_dataset(o.data);
  data::check_dataset_matches(ds, c, o.data);
  std::ostream* out = o.quiet ? nullptr : &std::cout;
  train::TrainResult r;
  if (!o.resume.empty()) {
    r = train::resume_training(o.resume, c, ds, t, out);
  } else {
    WorldModelParams<double> init;
    if (o.init.empty()) {
      init = init_params(c, o.seed);
    } else {  // the initial weights must be of the version the config (or the flag) states
      const io::File f = io::read(o.init);
      const bool stated = c.control_dim > 0 || !o.reference_version.empty();
      resolve_reference_version(f, c, stated ? std::optional<ReferenceVersion>(c.version) : std::nullopt, o.init);
      init = params_from_state_dict(f, c, o.init);
    }
    r = train::train_world_model(c, std::move(init), ds, t, out);
  }
  io::File f = state_dict(r.params, c);
  nlohmann::json training = nlohmann::json{{"mode", o.mode},
                                          {"epochs", o.epochs},
                                          {"batch", o.batch},
                                          {"lr", o.lr},
                                          {"clip", o.clip},
                                          {"seed", o.seed},
                                          {"init", o.init.empty() ? "fresh (seed)" : o.init},
                                          {"data", o.data},
                                          {"data_fingerprint", train::dataset_fingerprint(ds)},
                                          {"loss_config", to_json(t.loss)}};
  // The reference's rotation is not written, so reference runs keep their metadata byte for byte.
  if (t.rotation != RotationVariant::BorisReference) training["rotation"] = to_string(t.rotation);
  if (t.reduction != GradientReduction::Batched) training["reduction"] = gradient_reduction_name(t.reduction);
  f.metadata["training"] = training.dump();
  for (const char* key : {"teacher", "teacher_spec", "teacher_options"})
    if (ds.metadata.count(key)) f.metadata[std::string("data_") + key] = ds.metadata.at(key);
  if (t.shard.rank == 0) io::write_atomic(o.out, f);
  if (out && t.shard.rank == 0) {
    *out << "trained weights written to " << o.out << " (checkpoint " << t.checkpoint_path << ", log " << t.log_path << ")\n";
    if (!r.epochs.empty()) {
      const auto& last = r.epochs.back();
      *out << "final: loss " << last.train.at("total") << ", eval geodesic " << last.eval.geodesic;
      if (r.initial) *out << " (initial " << r.initial->geodesic << ")";
      *out << ", geo_miss " << last.eval.geo_miss << ", chart accuracy " << last.eval.chart_accuracy << "\n";
    }
  }
  return 0;
}

const bool registered = register_command(180, add_train);
}  // namespace

}  // namespace cwm::cli
