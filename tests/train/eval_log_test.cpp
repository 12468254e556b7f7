// The evaluation log of a training run (train/eval_log.hpp): its rows (step 0, the N grid, the
// last step) hold what the instruments measure on the fixed subset; it changes nothing in
// training (weights byte-identical with and without it); a resumed run's log equals an
// uninterrupted run's; bad options fail with one line and leave no file behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "data/teacher.hpp"
#include "integrators/fields/field_spec.hpp"
#include "model/model_io.hpp"
#include "support/run.hpp"
#include "support/training_fixture.hpp"
#include "train/curl_instruments.hpp"
#include "train/eval_log.hpp"
#include "train/trainer.hpp"

namespace cwm::test {
namespace {

std::vector<std::string> split(const std::string& row) {
  std::vector<std::string> v;
  std::stringstream ss(row);
  for (std::string x; std::getline(ss, x, ',');) v.push_back(x);
  return v;
}

// 40 sequences in batches of 16: 3 steps per epoch; 4 epochs: 12 steps; N = 5 is off the epoch
// grid and does not divide 12, so the rows are steps 0, 5, 10 and the last, 12.
train::TrainOptions options(const Scratch& d, const std::string& name) {
  train::TrainOptions o;
  o.epochs = 4, o.batch = 16, o.seed = 9, o.adam.lr = 0.005, o.eval_sequences = 8;
  o.checkpoint_path = d / (name + ".ckpt"), o.log_path = d / (name + ".csv");
  o.eval_every = 5, o.eval_log_path = d / (name + ".eval.csv");
  o.eval_log_provenance = {{"note", "test"}};
  return o;
}

// What the evaluation log should hold for the trained weights `w`: the run's loss and both
// instrument sets on the evaluation subset with the evaluation noise, computed directly.
struct Expected {
  LossResult loss;
  train::RolloutReadings readings;
};
Expected expected_row(const ModelConfig& c, const WorldModelParams<double>& w, const data::LatentDataset& ds,
                      const train::TrainOptions& o) {
  ModelConfig phase2 = c;
  phase2.use_jump = false;
  WorldModel<double> m(phase2, w);
  m.bind_chart_centers(ds.chart_centers);
  std::vector<Index> rows;
  for (Index s = 0; s < o.eval_sequences; ++s) rows.push_back(s);
  const Phase2Batch batch = data::rollout_batch(ds, rows);
  PhiloxNoise<double> n1(o.seed ^ train::kEvalNoiseKey), n2(o.seed ^ train::kEvalNoiseKey);
  return {phase2_loss_and_grad(m, batch, o.loss, n1, nullptr, o.rotation),
          train::evaluate_with_curl(m, batch, n2, phase2_step_params(m, o.rotation))};
}

TEST(EvalLog, RowsAtStepZeroEveryNStepsAndTheLastHoldTheInstruments) {
  const Scratch d("eval_log_rows");
  const data::LatentDataset ds = teacher_data(40, 5, 0.0);
  const ModelConfig c = small_config();
  const train::TrainOptions o = options(d, "run");
  const train::TrainResult r = train::train_world_model(c, init_params(c, 9), ds, o, nullptr);
  const auto l = lines(o.eval_log_path);
  // Provenance lines, the header, rows for steps 0, 5, 10, 12.
  size_t k = 0;
  while (k < l.size() && l[k].rfind("# ", 0) == 0) ++k;
  ASSERT_GE(k, 5u);
  EXPECT_EQ(l[0], "# log: cwm train evaluation");
  EXPECT_EQ(l[k - 1], "# note: test");
  const std::vector<std::string> columns = split(l[k]);
  EXPECT_EQ(columns, train::eval_log_columns({"total", "geodesic", "chart_transition", "momentum_reg", "energy_conservation",
                                              "hodge", "screened_poisson"}));
  ASSERT_EQ(l.size(), k + 5);
  std::vector<std::string> steps, epochs;
  for (size_t i = k + 1; i < l.size(); ++i) steps.push_back(split(l[i])[0]), epochs.push_back(split(l[i])[1]);
  EXPECT_EQ(steps, (std::vector<std::string>{"0", "5", "10", "12"}));
  EXPECT_EQ(epochs[1], train::format_number(5.0 / 3.0));
  EXPECT_EQ(epochs[3], "4");
  // The last row measures the trained model: the loss and both instrument sets on the subset.
  const Expected e = expected_row(c, r.params, ds, o);
  const LossResult& L = e.loss;
  const train::RolloutReadings& want = e.readings;
  const std::vector<std::string> last = split(l.back());
  auto cell = [&](const std::string& name) {
    const auto it = std::find(columns.begin(), columns.end(), name);
    EXPECT_NE(it, columns.end()) << name;
    return std::stod(last[size_t(it - columns.begin())]);
  };
  EXPECT_EQ(cell("eval_total"), L.terms.at("total"));
  EXPECT_EQ(cell("eval_screened_poisson"), L.terms.at("screened_poisson"));
  EXPECT_EQ(cell("eval_geo_miss"), want.rollout.geo_miss);
  EXPECT_EQ(cell("eval_hodge_sol"), want.rollout.hodge_sol);
  EXPECT_EQ(cell("curl_T_q50"), want.curl.T_q50);
  EXPECT_EQ(cell("curl_ratio_min"), want.curl.ratio_min);
  // The loss's geodesic and the instrument's are one quantity (written once): the same rollout.
  EXPECT_NEAR(cell("eval_geodesic"), want.rollout.geodesic, 1e-12 * want.rollout.geodesic);
  // The per-epoch log's instruments are the eval log's at the epoch's end (step 12).
  EXPECT_EQ(r.epochs.back().eval.geo_miss, want.rollout.geo_miss);
}

TEST(EvalLog, MeasuresTheRunsRotationAndPenalty) {
  // A run under the Cayley map with the curl-size penalty: the log has the penalty's term, and
  // its rollouts use the run's rotation (the curl instruments of the final model under Cayley).
  const Scratch d("eval_log_rotation");
  const data::LatentDataset ds = teacher_data(40, 5, 0.0);
  const ModelConfig c = small_config();
  train::TrainOptions o = options(d, "run");
  o.epochs = 2, o.rotation = RotationVariant::Cayley, o.loss.w_curl_size = 1.0;
  const train::TrainResult r = train::train_world_model(c, init_params(c, 9), ds, o, nullptr);
  const auto l = lines(o.eval_log_path);
  size_t k = 0;
  while (k < l.size() && l[k].rfind("# ", 0) == 0) ++k;
  const std::vector<std::string> columns = split(l[k]), last = split(l.back());
  const auto col = [&](const std::string& name) { return size_t(std::find(columns.begin(), columns.end(), name) - columns.begin()); };
  ASSERT_LT(col("eval_curl_size"), columns.size());
  const Expected e = expected_row(c, r.params, ds, o);
  const LossResult& L = e.loss;
  const train::RolloutReadings& want = e.readings;
  EXPECT_EQ(std::stod(last[col("eval_curl_size")]), L.terms.at("curl_size"));
  EXPECT_EQ(std::stod(last[col("curl_ratio_min")]), want.curl.ratio_min);
  EXPECT_EQ(std::stod(last[col("curl_T_q95")]), want.curl.T_q95);
  EXPECT_NEAR(want.curl.ratio_min, 1.0, 1e-12);  // Cayley keeps |p|
}

TEST(EvalLog, DoesNotChangeTraining) {
  const Scratch d("eval_log_unchanged");
  const data::LatentDataset ds = teacher_data(40, 5, 0.0);
  const ModelConfig c = small_config();
  const train::TrainOptions with = options(d, "with");
  train::TrainOptions without = options(d, "without");
  without.eval_every = 0, without.eval_log_path.clear();
  const train::TrainResult a = train::train_world_model(c, init_params(c, 9), ds, with, nullptr);
  const train::TrainResult b = train::train_world_model(c, init_params(c, 9), ds, without, nullptr);
  EXPECT_TRUE(weights_bytes(a.params, c) == weights_bytes(b.params, c));
  const io::File ka = io::read(with.checkpoint_path), kb = io::read(without.checkpoint_path);
  EXPECT_EQ(ka.metadata, kb.metadata);
  for (const auto& [name, t] : ka.tensors) EXPECT_TRUE(t.bytes == kb.tensors.at(name).bytes) << name;
  const auto la = lines(with.log_path), lb = lines(without.log_path);
  ASSERT_EQ(la.size(), lb.size());
  for (size_t i = 1; i < la.size(); ++i) EXPECT_EQ(without_seconds(la[i]), without_seconds(lb[i]));
  EXPECT_FALSE(std::filesystem::exists(d / "without.eval.csv"));
}

TEST(EvalLog, AResumedRunsLogEqualsTheUninterruptedOne) {
  const Scratch d("eval_log_resume");
  const data::LatentDataset ds = teacher_data(40, 5, 0.0);
  const ModelConfig c = small_config();
  const train::TrainOptions full = options(d, "full");
  train::train_world_model(c, init_params(c, 9), ds, full, nullptr);
  // The first part stops after 2 epochs (6 steps), its log ending with the off-grid last step 6;
  // an interrupted run may also have logged rows after its checkpoint (step 10 here).
  train::TrainOptions first = options(d, "part");
  first.epochs = 2;
  train::train_world_model(c, init_params(c, 9), ds, first, nullptr);
  const auto part_lines = lines(first.eval_log_path);
  EXPECT_EQ(split(part_lines.back())[0], "6");
  std::ofstream(first.eval_log_path, std::ios::app) << "10,3.3,1,2,3\n";
  // Resumed to 3 epochs, then to 4: each part's last row is dropped by the next.
  train::TrainOptions mid = options(d, "part");
  mid.epochs = 3;
  train::resume_training(first.checkpoint_path, c, ds, mid, nullptr);
  const train::TrainOptions rest = options(d, "part");
  train::resume_training(first.checkpoint_path, c, ds, rest, nullptr);
  EXPECT_EQ(lines(rest.eval_log_path), lines(full.eval_log_path));
  // Resuming with nothing left to do writes the last row again, unchanged.
  train::resume_training(first.checkpoint_path, c, ds, rest, nullptr);
  EXPECT_EQ(lines(rest.eval_log_path), lines(full.eval_log_path));
}

TEST(EvalLog, ResumeRefusesAnotherRunsLogOrNone) {
  const Scratch d("eval_log_resume_refuse");
  const data::LatentDataset ds = teacher_data(40, 5, 0.0);
  const ModelConfig c = small_config();
  train::TrainOptions o = options(d, "run");
  o.epochs = 1;
  train::train_world_model(c, init_params(c, 9), ds, o, nullptr);
  train::TrainOptions other = o;
  other.epochs = 2, other.eval_every = 4;
  EXPECT_THROW(train::resume_training(o.checkpoint_path, c, ds, other, nullptr), InputError);
  other = o;
  other.epochs = 2, other.eval_log_path = d / "missing.eval.csv";
  EXPECT_THROW(train::resume_training(o.checkpoint_path, c, ds, other, nullptr), InputError);
}

TEST(EvalLog, BadOptionsAreInputErrors) {
  const Scratch d("eval_log_bad");
  const data::LatentDataset ds = teacher_data(16, 4, 0.0);
  const ModelConfig c = small_config();
  train::TrainOptions o = options(d, "run");
  o.eval_every = 0;
  EXPECT_THROW(train::train_world_model(c, init_params(c, 9), ds, o, nullptr), InputError);
  o = options(d, "run");
  o.eval_log_path.clear();
  EXPECT_THROW(train::train_world_model(c, init_params(c, 9), ds, o, nullptr), InputError);
  o = options(d, "run");
  o.mode = train::TrainMode::Diffusion;
  EXPECT_THROW(train::train_world_model(c, init_params(c, 9), ds, o, nullptr), InputError);
  EXPECT_TRUE(std::filesystem::is_empty(d.dir));
}

// The CLI: --eval-every N [--eval-log FILE]; bad values fail before anything is written.
class CliEvalLog : public ::testing::Test {
 protected:
  Scratch s{std::string("cli_eval_log_") + ::testing::UnitTest::GetInstance()->current_test_info()->name()};
  void SetUp() override {
    std::ofstream(s / "config.json") << R"({"latent_dim": 4, "action_dim": 2, "num_charts": 3, "d_model": 8})";
    const auto r = run_cwm("make-data --teacher 'hyperbolic-drive+multiplane-curl:s=2' --config " + (s / "config.json") +
                               " --sequences 24 --length 4 --seed 2 --out " + (s / "data.safetensors"),
                           s.dir);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  std::string train_args(const std::string& out) const {
    return "train --data " + (s / "data.safetensors") + " --config " + (s / "config.json") +
           " --epochs 2 --batch 8 --seed 5 --eval-sequences 8 --out " + out;
  }
  void expect_rejected(const std::string& args, const std::string& needle) {
    const auto r = run_cwm(args, s.dir);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_EQ(r.err_lines(), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "message: " << r.err << " should mention: " << needle;
    for (const char* f : {"bad.safetensors", "bad.ckpt.safetensors", "bad.train.csv", "bad.eval.csv"})
      EXPECT_FALSE(std::filesystem::exists(s / f)) << f;
  }
};

TEST_F(CliEvalLog, WritesTheLogBesideTheWeights) {
  const auto r = run_cwm(train_args(s / "w.safetensors") + " --eval-every 2", s.dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto l = lines(s / "w.eval.csv");
  ASSERT_FALSE(l.empty());
  EXPECT_EQ(l[0], "# log: cwm train evaluation");
  EXPECT_NE(std::find(l.begin(), l.end(), std::string("# cwm: ") + CWM_VERSION), l.end());
  // 3 steps per epoch, 6 in all: steps 0, 2, 4, 6.
  EXPECT_EQ(split(l.back())[0], "6");
  EXPECT_EQ(split(l[l.size() - 4])[0], "0");
}

TEST_F(CliEvalLog, RejectsBadValues) {
  const std::string out = s / "bad.safetensors";
  expect_rejected(train_args(out) + " --eval-every 0", "--eval-every must be >= 1");
  expect_rejected(train_args(out) + " --eval-every -3", "--eval-every must be >= 1");
  expect_rejected(train_args(out) + " --eval-log " + (s / "bad.eval.csv"), "--eval-log needs --eval-every");
  expect_rejected(train_args(out) + " --eval-every 2 --eval-log " + (s / "no-such-dir/e.csv"), "no-such-dir");
  expect_rejected(train_args(out) + " --eval-every 2 --mode diffusion", "--mode rollout");
}

}  // namespace
}  // namespace cwm::test
