// `cwm train --rotation` and the curl-size penalty end to end: cayley and exp train and say so in
// the weights' __metadata__.training; the reference's rotation and a zero penalty leave the output
// byte for byte as without the options; a checkpoint resumes only under its own variant (and then
// reproduces the uninterrupted run); the penalty adds its CSV column; bad names and combinations
// fail with one line and no output.
#include <gtest/gtest.h>

#include <filesystem>

#include "io/safetensors.hpp"
#include "support/run.hpp"

namespace cwm::test {
namespace {

class CliTrainRotation : public ::testing::Test {
 protected:
  Scratch s{std::string("cli_train_rotation_") + ::testing::UnitTest::GetInstance()->current_test_info()->name()};
  void SetUp() override {
    std::ofstream(s / "config.json")
        << R"({"latent_dim": 4, "action_dim": 2, "num_charts": 3, "d_model": 8, "dt": 0.01, "gamma_friction": 1.0,
               "T_c": 0.1, "alpha_potential": 0.5, "beta_curl": 0.1, "gamma_risk": 0.01, "use_boris": true,
               "use_jump": true, "n_refine_steps": 3, "jump_beta": 1.0, "min_length": 0.03})";
    std::ofstream(s / "penalty.json") << R"({"w_curl_size": 0.5})";
    std::ofstream(s / "zero.json") << R"({"w_curl_size": 0})";
    const auto r = run_cwm("make-data --teacher 'harmonic:omega=2+multiplane-curl:s=2' --config " + (s / "config.json") +
                               " --sequences 16 --length 4 --seed 3 --out " + (s / "data.safetensors"),
                           s.dir);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  std::string train(const std::string& out, int epochs, const std::string& extra = "") const {
    return "train --data " + (s / "data.safetensors") + " --config " + (s / "config.json") + " --epochs " +
           std::to_string(epochs) + " --batch 8 --lr 0.01 --seed 5 --out " + (s / out) + extra;
  }
  void expect_rejected(const std::string& args, const std::string& needle) {
    const auto r = run_cwm(args, s.dir);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_EQ(r.err_lines(), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "message: " << r.err << " should mention: " << needle;
    EXPECT_FALSE(std::filesystem::exists(s / "bad.safetensors"));
  }
  std::string training_metadata(const std::string& file) const { return io::read(s / file).metadata.at("training"); }
};

TEST_F(CliTrainRotation, VariantsTrainAndAreRecorded) {
  ASSERT_EQ(run_cwm(train("ref.safetensors", 2), s.dir).code, 0);
  ASSERT_EQ(run_cwm(train("ref2.safetensors", 2, " --rotation boris-reference --loss-config " + (s / "zero.json")), s.dir).code, 0);
  EXPECT_TRUE(slurp(s / "ref.safetensors") == slurp(s / "ref2.safetensors")) << "the reference's rotation and no penalty are the defaults";
  EXPECT_EQ(training_metadata("ref.safetensors").find("\"rotation\""), std::string::npos);
  EXPECT_EQ(training_metadata("ref.safetensors").find("w_curl_size"), std::string::npos);
  for (const std::string v : {"cayley", "exp"}) {
    const auto r = run_cwm(train(v + ".safetensors", 2, " --rotation " + v), s.dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(training_metadata(v + ".safetensors").find("\"rotation\":\"" + v + "\""), std::string::npos)
        << training_metadata(v + ".safetensors");
    EXPECT_FALSE(slurp(s / (v + ".safetensors")) == slurp(s / "ref.safetensors")) << v << " trains a different model";
  }
}

TEST_F(CliTrainRotation, ResumeKeepsTheVariant) {
  const std::string cayley = " --rotation cayley";
  ASSERT_EQ(run_cwm(train("full.safetensors", 2, cayley), s.dir).code, 0);
  ASSERT_EQ(run_cwm(train("part.safetensors", 1, cayley), s.dir).code, 0);
  expect_rejected(train("bad.safetensors", 2, " --resume " + (s / "part.ckpt.safetensors")),
                  "the checkpoint was made with rotation = \"cayley\", this run has \"boris-reference\"");
  expect_rejected(train("bad.safetensors", 2, " --rotation exp --resume " + (s / "part.ckpt.safetensors")), "rotation");
  const auto r = run_cwm(train("part.safetensors", 2, cayley + " --resume " + (s / "part.ckpt.safetensors")), s.dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(slurp(s / "full.safetensors") == slurp(s / "part.safetensors"));
  // ... and a reference checkpoint does not resume under cayley.
  ASSERT_EQ(run_cwm(train("ref.safetensors", 1), s.dir).code, 0);
  expect_rejected(train("bad.safetensors", 2, cayley + " --resume " + (s / "ref.ckpt.safetensors")),
                  "the checkpoint was made with rotation = \"boris-reference\", this run has \"cayley\"");
}

TEST_F(CliTrainRotation, PenaltyIsLoggedRecordedAndResumedOnlyWithItself) {
  ASSERT_EQ(run_cwm(train("pen.safetensors", 1, " --loss-config " + (s / "penalty.json")), s.dir).code, 0);
  const std::string csv = slurp(s / "pen.train.csv");
  EXPECT_NE(csv.find(",train_screened_poisson,train_curl_size,eval_geodesic,"), std::string::npos) << csv;
  EXPECT_NE(training_metadata("pen.safetensors").find("\"w_curl_size\":0.5"), std::string::npos);
  expect_rejected(train("bad.safetensors", 2, " --resume " + (s / "pen.ckpt.safetensors")), "loss_config");
  EXPECT_EQ(run_cwm(train("pen.safetensors", 2, " --loss-config " + (s / "penalty.json") + " --resume " + (s / "pen.ckpt.safetensors")), s.dir).code, 0);
}

TEST_F(CliTrainRotation, RejectsBadNamesAndCombinations) {
  expect_rejected(train("bad.safetensors", 1, " --rotation boris-tan"),
                  "rotation variant 'boris-tan' cannot be trained (trainable: boris-reference, cayley, exp)");
  expect_rejected(train("bad.safetensors", 1, " --rotation sideways"), "trainable: boris-reference, cayley, exp");
  expect_rejected(train("bad.safetensors", 1, " --mode diffusion --rotation exp"), "applies to the rollout mode only");
  expect_rejected(train("bad.safetensors", 1, " --mode diffusion --loss-config " + (s / "penalty.json")),
                  "\"w_curl_size\" applies to the rollout mode only");
}

}  // namespace
}  // namespace cwm::test
