// The pieces the learned_curl study stands on: scaling the curl head's output scales F exactly
// (and scaling the spectrally normalised last layer would not), the training sweep's files are
// read and refused as they should be, the PyTorch training log parses, and the default model's
// training data come back with the fingerprint its weights record.
#include <gtest/gtest.h>

#include <cmath>

#include "common/curl_scaling.hpp"
#include "common/study_cli.hpp"
#include "common/study_models.hpp"
#include "common/torch_training_log.hpp"
#include "common/training_data.hpp"
#include "common/training_runs.hpp"
#include "model/model_io.hpp"
#include "model/sample_inputs.hpp"
#include "studies/study_test_support.hpp"

namespace cwm::study {
namespace {

namespace fs = std::filesystem;
using testing::ScratchDir;
using testing::spit;

// Every listed model: F of the scaled model is s F, and nothing else changes.
TEST(CurlScaling, ScalesTheCurlExactlyAndNothingElse) {
  for (const StudyModel& sm : listed_models()) {
    const WorldModel<double> m = load_world_model(sm.weights.string());
    const RolloutInputs in = sample_rollout_inputs(m.config(), 8, 1, 0.8, 11);
    const Mat<double> a = in.actions.leftCols(m.config().action_width());
    const Mat<double> F = m.curl(in.z0, a);
    ASSERT_GT(F.norm(), 0) << sm.name;
    for (double s : {0.0, 1e-3, 0.37, 1.0, 2.0, 50.0}) {
      const WorldModel<double> ms = with_scaled_curl(m, s);
      EXPECT_LE((ms.curl(in.z0, a) - s * F).norm(), 1e-13 * (1 + s) * F.norm()) << sm.name << " s = " << s;
      Mat<double> f0, p0, f1, p1;
      m.potential(in.z0, in.rw0, f0, p0);
      ms.potential(in.z0, in.rw0, f1, p1);
      EXPECT_EQ(f0, f1) << sm.name;
      EXPECT_EQ(m.chart_logits(in.z0, a, in.rw0), ms.chart_logits(in.z0, a, in.rw0)) << sm.name;
      EXPECT_EQ(m.control(in.z0, a, in.rw0), ms.control(in.z0, a, in.rw0)) << sm.name;
    }
  }
}

// Why the scaling is not done on curl_net.out: its applied weight is W / max(sigma, 1), so with
// s sigma > 1 the layer applies W / sigma whatever s is, and F changes by max(sigma, 1) / sigma.
TEST(CurlScaling, ScalingTheSpectralLastLayerSaturates) {
  const WorldModel<double> m = load_world_model(shipped_weights().string());
  const auto& out = m.params().curl_net.out;
  const double sigma = nn::spectral_sigma<double>(out.weight, Vec<double>(out.u.col(0)));
  const double s = 4.0 / sigma;  // s sigma = 4: the cap binds
  WorldModel<double> w = m;
  w.mutable_params().curl_net.out.weight *= s;
  w.prepare();
  const RolloutInputs in = sample_rollout_inputs(m.config(), 8, 1, 0.8, 12);
  const Mat<double> a = in.actions.leftCols(m.config().action_width());
  const Mat<double> F = m.curl(in.z0, a), Fw = w.curl(in.z0, a);
  EXPECT_LE((Fw - std::max(sigma, 1.0) / sigma * F).norm(), 1e-12 * F.norm());
  EXPECT_GT((Fw - s * F).norm(), 0.5 * s * F.norm());
}

const char* kManifestHeader = "run,config,d_model,rotation,temperature,w_curl,seed,epochs,steps,eval_every,weights\n";

// A sweep directory with one run whose eval log is `eval`.
fs::path write_sweep(const fs::path& dir, const std::string& eval) {
  fs::create_directories(dir);
  spit(dir / "manifest.csv", std::string(kManifestHeader) + "a-s1,a,32,boris-reference,0.1,0,1,1,4,2,\n");
  spit(dir / "a-s1.eval.csv", eval);
  spit(dir / "a-s1.train.csv", "# study: x\nepoch,steps,train_total\n1,4,0.5\n");
  return dir;
}

TEST(TrainingRuns, ReadsManifestAndLogs) {
  ScratchDir scratch;
  const fs::path d = write_sweep(scratch.path() / "ok", "# cwm: 1\nstep,epoch,eval_geodesic,curl_T_q50\n0,0,0.3,1e-6\n2,0.5,0.2,2e-5\n4,1,0.1,nan\n");
  const std::vector<TrainingRun> runs = read_training_runs(d, {"curl_T_q50"});
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].run, "a-s1");
  EXPECT_EQ(runs[0].d_model, 32);
  EXPECT_EQ(runs[0].steps, 4);
  EXPECT_EQ(runs[0].eval.rows(), 3u);
  EXPECT_EQ(eval_row_at(runs[0], 2), 1u);
  EXPECT_THROW(eval_row_at(runs[0], 3), InputError);
  EXPECT_EQ(run_configs(runs), std::vector<std::string>{"a"});
}

TEST(TrainingRuns, RefusesMissingOrMalformedFiles) {
  ScratchDir scratch;
  EXPECT_THROW(read_training_runs(scratch.path() / "nothing", {}), InputError);
  const std::string good = "step,epoch,curl_T_q50\n0,0,1e-6\n2,1,1e-5\n";
  EXPECT_THROW(read_training_runs(write_sweep(scratch.path() / "col", good), {"curl_T_q95"}), InputError);
  EXPECT_THROW(read_training_runs(write_sweep(scratch.path() / "num", "step,epoch,curl_T_q50\n0,0,abc\n"), {}), InputError);
  EXPECT_THROW(read_training_runs(write_sweep(scratch.path() / "order", "step,epoch,curl_T_q50\n2,0,1\n2,1,1\n"), {}),
               InputError);
  EXPECT_THROW(read_training_runs(write_sweep(scratch.path() / "width", "step,epoch,curl_T_q50\n0,0\n"), {}), InputError);
  EXPECT_THROW(read_training_runs(write_sweep(scratch.path() / "empty", "step,epoch,curl_T_q50\n"), {}), InputError);
  const fs::path no_log = write_sweep(scratch.path() / "nolog", good);
  fs::remove(no_log / "a-s1.eval.csv");
  EXPECT_THROW(read_training_runs(no_log, {}), InputError);
}

TEST(TorchTrainingLog, ParsesBothKindsOfLineAndRefusesOthers) {
  ScratchDir scratch;
  const fs::path ok = scratch.path() / "ok.log", bad = scratch.path() / "bad.log";
  spit(ok, "step    0  |T|_F median 8.2e-07 max 2.63e-06  (0 s)\n  step 0 loss 1.4106\n\nstep 1280  |T|_F median 0.0301 max 0.0608  (1406 s)\n");
  const TorchTrainingLog log = read_torch_training_log(ok);
  ASSERT_EQ(log.curl.size(), 2u);
  ASSERT_EQ(log.loss.size(), 1u);
  EXPECT_EQ(log.curl[1].step, 1280);
  EXPECT_EQ(log.curl[1].T_median, 0.0301);
  EXPECT_EQ(log.curl[1].T_max, 0.0608);
  EXPECT_EQ(log.loss[0].loss, 1.4106);
  spit(bad, "step 0 loss 1.4\nsomething else\n");
  EXPECT_THROW(read_torch_training_log(bad), InputError);
  EXPECT_THROW(read_torch_training_log(scratch.path() / "missing.log"), InputError);
  // The shipped log is in that format.
  EXPECT_GT(read_torch_training_log(fs::path(CWM_SOURCE_DIR) / "results/model/torch-d32.train.log").curl.size(), 2u);
}

TEST(TrainingData, DefaultModelDataRegenerateWithTheirFingerprint) {
  const RegeneratedData d = regenerate_training_data(shipped_weights());
  EXPECT_EQ(d.data.S, 4096);
  EXPECT_EQ(d.data.D, d.config.latent_dim);
  EXPECT_TRUE(d.teacher->has_curl());
#ifndef CWM_SANITIZED
  EXPECT_TRUE(d.fingerprint_matches()) << d.fingerprint << " vs " << d.recorded_fingerprint;
#endif
}

TEST(TrainingData, ModelWithoutTeacherMetadataIsRefused) {
  // The PyTorch-trained model records its own training, not cwm's data options.
  EXPECT_THROW(regenerate_training_data(select_models("torch-d32").at(0).weights), InputError);
}

}  // namespace
}  // namespace cwm::study
