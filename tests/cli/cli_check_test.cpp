// `cwm check` end to end: the golden outputs of the PyTorch implementation agree (exit 0), the
// same outputs from `cwm rollout` agree, one perturbed tensor disagrees (exit 3) with its step
// named, and bad invocations fail with one line (exit 1 or 2).
#include <gtest/gtest.h>

#include "io/safetensors.hpp"
#include "support/golden.hpp"
#include "support/run.hpp"

namespace cwm::test {
namespace {

std::string shipped_weights_for_test() { return std::string(CWM_SOURCE_DIR) + "/results/model/default.weights.safetensors"; }

std::string golden_check(const std::string& name, const std::string& outputs, const std::string& extra = "") {
  return "check --weights " + golden_path(name, "weights") + " --inputs " + golden_path(name, "io") + " --outputs " + outputs +
         " " + extra;
}

TEST(CliCheck, GoldenOutputsAgree) {
  Scratch s("check_golden");
  for (const std::string extra : {"", "--stepwise", "--dtype float32"}) {
    const auto r = run_cwm(golden_check("default", golden_path("default", "io"), extra), s.dir);
    EXPECT_EQ(r.code, 0) << extra << "\n" << r.out << r.err;
    EXPECT_NE(r.out.find("verdict: AGREE"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("z_trajectory"), std::string::npos);
  }
}

TEST(CliCheck, OwnRolloutFileAgrees) {
  Scratch s("check_own");
  const auto roll = run_cwm("rollout --weights " + golden_path("v2/tiny", "weights") + " --inputs " +
                                golden_path("v2/tiny", "io") + " --out " + (s / "mine.safetensors"),
                            s.dir);
  ASSERT_EQ(roll.code, 0) << roll.err;
  const auto r = run_cwm(golden_check("v2/tiny", s / "mine.safetensors", "--stepwise"), s.dir);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
}

TEST(CliCheck, PerturbedTensorDisagreesAndIsNamed) {
  Scratch s("check_perturbed");
  const Golden g("default");
  io::File f;
  for (const auto& [name, t] : g.io.tensors)
    if (name.rfind("output.", 0) == 0) f.tensors[name] = t;
  std::vector<double> m = f.at("output.momenta").to_doubles();
  const int64_t H = f.at("output.momenta").shape[1], D = f.at("output.momenta").shape[2];
  m[(0 * H + 2) * D + 2] += 1e-5;  // b = 0, t = 2, i = 2
  f.tensors["output.momenta"] = io::Tensor::from_doubles(io::DType::F64, f.at("output.momenta").shape, m);
  io::write_atomic(s / "theirs.safetensors", f);
  const auto r = run_cwm(golden_check("default", s / "theirs.safetensors", "--stepwise"), s.dir);
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("first departure: horizon step 2, the integrator's sub-steps (p) (momenta at b=0 t=2 i=2)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("verdict: DISAGREE"), std::string::npos);
}

// sample-inputs --noise-seed S writes the draws `rollout --seed S` makes: the two rollouts are
// the same bytes, and the shipped model's own rollout passes its check with those draws.
TEST(CliCheck, SampledNoiseIsTheRolloutsOwnDraws) {
  Scratch s("check_sampled_noise");
  const std::string w = shipped_weights_for_test();
  ASSERT_EQ(run_cwm("sample-inputs --weights " + w + " --batch 5 --horizon 3 --seed 4 --out " + (s / "plain.safetensors"), s.dir).code, 0);
  ASSERT_EQ(run_cwm("sample-inputs --weights " + w + " --batch 5 --horizon 3 --seed 4 --noise-seed 9 --out " + (s / "noisy.safetensors"),
                    s.dir).code, 0);
  ASSERT_EQ(run_cwm("rollout --weights " + w + " --inputs " + (s / "plain.safetensors") + " --seed 9 --out " + (s / "a.safetensors"), s.dir).code, 0);
  ASSERT_EQ(run_cwm("rollout --weights " + w + " --inputs " + (s / "noisy.safetensors") + " --out " + (s / "b.safetensors"), s.dir).code, 0);
  const io::File a = io::read(s / "a.safetensors"), b = io::read(s / "b.safetensors");
  for (const auto& [name, t] : a.tensors) EXPECT_EQ(t.bytes, b.at(name).bytes) << name;
  const auto r = run_cwm("check --weights " + w + " --inputs " + (s / "noisy.safetensors") + " --outputs " + (s / "b.safetensors"), s.dir);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
}

TEST(CliCheck, BadInvocationsFailWithOneLine) {
  Scratch s("check_bad");
  const auto bad_dtype = run_cwm(golden_check("default", golden_path("default", "io"), "--dtype float16"), s.dir);
  EXPECT_EQ(bad_dtype.code, 1);
  EXPECT_EQ(bad_dtype.err_lines(), 1) << bad_dtype.err;
  EXPECT_NE(bad_dtype.err.find("float16"), std::string::npos);
  const auto missing = run_cwm(golden_check("default", s / "nope.safetensors"), s.dir);
  EXPECT_EQ(missing.code, 1);
  EXPECT_EQ(missing.err_lines(), 1) << missing.err;
  const auto wrong_case = run_cwm(golden_check("tiny", golden_path("default", "io")), s.dir);  // D = 3 model, D = 16 inputs
  EXPECT_EQ(wrong_case.code, 1);
  EXPECT_EQ(wrong_case.err_lines(), 1) << wrong_case.err;
  const auto no_outputs = run_cwm("check --inputs " + golden_path("default", "io"), s.dir);
  EXPECT_EQ(no_outputs.code, 2);
}

}  // namespace
}  // namespace cwm::test
