// `cwm make-data` and `cwm train` end to end: data from a teacher, training with its CSV and
// checkpoint, `cwm info` on the result, --resume reproducing the uninterrupted output file byte
// for byte, and one clean failure (one line on stderr, nonzero exit, no output) per class of bad
// data or options.
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>

#include "data/latent_dataset.hpp"
#include "support/run.hpp"

namespace cwm::test {
namespace {

const char* kConfig =
    R"({"latent_dim": 4, "action_dim": 2, "num_charts": 3, "d_model": 8, "dt": 0.01, "gamma_friction": 1.0,
        "T_c": 0.1, "alpha_potential": 0.5, "beta_curl": 0.1, "gamma_risk": 0.01, "use_boris": true,
        "use_jump": true, "n_refine_steps": 3, "jump_beta": 1.0, "min_length": 0.03})";
const char* kTeacher = "'hyperbolic-drive:alpha=0.5+harmonic:omega=2+multiplane-curl:s=2'";

class CliTrain : public ::testing::Test {
 protected:
  Scratch s{std::string("cli_train_") + ::testing::UnitTest::GetInstance()->current_test_info()->name()};
  void SetUp() override {
    std::ofstream(s / "config.json") << kConfig;
    const auto r = run_cwm(std::string("make-data --teacher ") + kTeacher + " --config " + (s / "config.json") +
                               " --sequences 32 --length 5 --seed 2 --jump-probability 0.05 --out " + (s / "data.safetensors"),
                           s.dir);
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_NE(r.out.find("32 sequences x 5 frames"), std::string::npos) << r.out;
  }
  std::string train_args(const std::string& data, const std::string& out, int epochs) const {
    return "train --data " + data + " --config " + (s / "config.json") + " --epochs " + std::to_string(epochs) +
           " --batch 8 --lr 0.01 --seed 5 --out " + out;
  }
  void expect_rejected(const std::string& args, const std::string& needle) {
    const auto r = run_cwm(args, s.dir);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_EQ(r.err_lines(), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "message: " << r.err << " should mention: " << needle;
    EXPECT_FALSE(std::filesystem::exists(s / "bad.weights.safetensors"));
    EXPECT_FALSE(std::filesystem::exists(s / "bad.weights.ckpt.safetensors"));
  }
  // Writes a modified copy of the data and expects training on it to be refused.
  void expect_bad_data(const io::File& f, const std::string& needle) {
    io::write_atomic(s / "bad.data.safetensors", f);
    expect_rejected(train_args(s / "bad.data.safetensors", s / "bad.weights.safetensors", 2), needle);
  }
  static void set(io::File& f, const std::string& name, size_t i, double x) {
    io::Tensor& t = f.tensors.at(name);
    std::vector<double> v = t.to_doubles();
    v[i] = x;
    t = io::Tensor::from_doubles(t.dtype, t.shape, v);
  }
};

TEST_F(CliTrain, TrainsWritesLogAndCheckpointAndInfoReadsTheResult) {
  const auto r = run_cwm(train_args(s / "data.safetensors", s / "w.safetensors", 3), s.dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << "no progress bar without a terminal: " << r.err;
  EXPECT_NE(r.out.find("epoch 0/3  initial model"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("epoch 3/3  loss"), std::string::npos) << r.out;
  const std::string csv = slurp(s / "w.train.csv");
  EXPECT_EQ(csv.rfind("epoch,seconds,steps,lr,grad_norm,clipped_fraction,train_total,train_geodesic,", 0), 0u) << csv;
  EXPECT_NE(csv.find("eval_geo_miss,eval_chart_accuracy,eval_energy_var,eval_hodge_cons"), std::string::npos);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);  // header + epochs 0..3
  EXPECT_TRUE(std::filesystem::exists(s / "w.ckpt.safetensors"));
  const auto info = run_cwm("info " + (s / "w.safetensors"), s.dir);
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_NE(info.out.find("\"latent_dim\":4"), std::string::npos) << info.out;
  const io::File w = io::read(s / "w.safetensors");
  EXPECT_NE(w.metadata.at("training").find("\"mode\":\"rollout\""), std::string::npos);
  EXPECT_NE(w.metadata.at("data_teacher").find("linear-control"), std::string::npos);
  // The trained model rolls out.
  ASSERT_EQ(run_cwm("sample-inputs --weights " + (s / "w.safetensors") + " --batch 4 --horizon 3 --out " + (s / "in.safetensors"), s.dir).code, 0);
  const auto ro = run_cwm("rollout --weights " + (s / "w.safetensors") + " --inputs " + (s / "in.safetensors") + " --out " +
                              (s / "ro.safetensors") + " --summary",
                          s.dir);
  EXPECT_EQ(ro.code, 0) << ro.err;
}

TEST_F(CliTrain, ResumeReproducesTheUninterruptedRunByteForByte) {
  for (const std::string mode : {"rollout", "diffusion"}) {
    const std::string m = " --mode " + mode;
    ASSERT_EQ(run_cwm(train_args(s / "data.safetensors", s / "full.safetensors", 3) + m, s.dir).code, 0);
    ASSERT_EQ(run_cwm(train_args(s / "data.safetensors", s / "part.safetensors", 1) + m, s.dir).code, 0);
    const auto r = run_cwm(train_args(s / "data.safetensors", s / "part.safetensors", 3) + m + " --resume " +
                               (s / "part.ckpt.safetensors"),
                           s.dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.out.find("epoch 1/3"), std::string::npos) << "a resumed run starts after its checkpoint: " << r.out;
    EXPECT_TRUE(slurp(s / "full.safetensors") == slurp(s / "part.safetensors")) << mode;
    EXPECT_TRUE(slurp(s / "full.ckpt.safetensors") == slurp(s / "part.ckpt.safetensors")) << mode;
  }
}

TEST_F(CliTrain, RejectsBadDataBeforeTraining) {
  const io::File good = io::read(s / "data.safetensors");
  io::File f = good;  // shape mismatch
  f.tensors["rw_all"] = io::Tensor::from_doubles(io::DType::F64, {32, 4, 3}, std::vector<double>(384, 1.0 / 3));
  expect_bad_data(f, "'rw_all' has shape [32, 4, 3], expected [32, 5, 3]");
  f = good;  // chart index out of range
  std::vector<int64_t> k = f.at("K_all").to_int64();
  k[11] = 7;
  f.tensors["K_all"] = io::Tensor::from_int64(io::DType::I64, {32, 5}, k);
  expect_bad_data(f, "K_all[2, 1] = 7 is outside [0, 3)");
  f = good;  // a point outside the ball
  set(f, "z_all", 3 * 20 + 4 + 2, 1.01);
  expect_bad_data(f, "z_all[3, 1] lies outside the unit ball");
  f = good;  // NaN
  set(f, "actions", 5, std::numeric_limits<double>::quiet_NaN());
  expect_bad_data(f, "'actions' has a non-finite entry");
  f = good;  // data of another model
  f.tensors["actions"] = io::Tensor::from_doubles(io::DType::F64, {32, 5, 3}, std::vector<double>(480, 0.0));
  expect_bad_data(f, "action dimension 3 vs the model's action_dim 2");
  expect_rejected(train_args(s / "missing.safetensors", s / "bad.weights.safetensors", 2), "missing.safetensors");
}

TEST_F(CliTrain, RejectsBadOptions) {
  const std::string data = s / "data.safetensors", out = s / "bad.weights.safetensors";
  expect_rejected(train_args(data, out, 0), "--epochs must be >= 1");
  expect_rejected(train_args(data, out, 2) + " --mode sideways", "--mode");
  std::string zero_lr = train_args(data, out, 2);
  zero_lr.replace(zero_lr.find("--lr 0.01"), 9, "--lr 0");
  expect_rejected(zero_lr, "learning rate");
  expect_rejected(train_args(data, out, 2) + " --resume " + data + " --init " + data, "exclusive");
  expect_rejected(train_args(data, out, 2) + " --resume " + data, "not a training checkpoint");
  expect_rejected("make-data --teacher nonsense --sequences 2 --length 3 --seed 1 --config " + (s / "config.json") +
                      " --out " + (s / "bad.weights.safetensors"),
                  "unknown field 'nonsense'");
  expect_rejected(std::string("make-data --teacher ") + kTeacher + " --sequences 2 --length 1 --seed 1 --config " +
                      (s / "config.json") + " --out " + (s / "bad.weights.safetensors"),
                  "--length must be >= 2");
}

}  // namespace
}  // namespace cwm::test
