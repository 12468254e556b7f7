// check_rollout: the PyTorch implementation's own golden outputs agree with the oracle at float64
// (whole and step-wise), cwm's float path agrees at float32 and not at float64, a perturbation of
// one tensor at one step is named with its step and operation, wrong weights disagree, and a jump
// decision flipped at a rounding-level tie is reported as such, not as a failure.
#include <gtest/gtest.h>

#include "check/check_rollout.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "support/golden.hpp"

namespace cwm::test {
namespace {

using check::CheckOptions;
using check::CheckReport;
using check::OtherDType;

CheckOptions opts(OtherDType d, bool stepwise) {
  CheckOptions o;
  o.dtype = d, o.stepwise = stepwise;
  return o;
}

const check::TensorRow& row(const CheckReport& r, const std::string& name) {
  for (const auto& x : r.rows)
    if (x.name == name) return x;
  throw std::runtime_error("no row " + name);
}

// The golden outputs under output.* only (what another implementation would hand over).
io::File outputs_of(const Golden& g) {
  io::File f;
  for (const auto& [name, t] : g.io.tensors)
    if (name.rfind("output.", 0) == 0) f.tensors[name] = t;
  return f;
}

class GoldenOutputs : public ::testing::TestWithParam<std::string> {};

TEST_P(GoldenOutputs, AgreeAtFloat64WholeAndStepwise) {
  const Golden g(GetParam());
  const WorldModel<double> m = g.model();
  const RolloutInputs in = read_rollout_inputs(g.io, g.config, g.name);
  for (bool stepwise : {false, true}) {
    const CheckReport r = check::check_rollout(m, in, outputs_of(g), opts(OtherDType::Float64, stepwise));
    EXPECT_TRUE(r.pass) << g.name << (stepwise ? " step-wise\n" : " whole\n") << check::format_report(r);
    EXPECT_FALSE(r.first);
    for (const auto& x : r.rows) EXPECT_TRUE(x.provided) << x.name;
  }
}

std::vector<std::string> every_case() {
  std::vector<std::string> c = golden_cases();
  for (const auto* more : {&golden_v2_cases(), &golden_risk_cases()}) c.insert(c.end(), more->begin(), more->end());
  return c;
}
INSTANTIATE_TEST_SUITE_P(EveryCase, GoldenOutputs, ::testing::ValuesIn(every_case()), golden_test_name);

// cwm's own float path, as a float32 port would produce it.
io::File float_outputs(const Golden& g, const RolloutInputs& in) {
  const WorldModel<double> m = g.model();
  const WorldModel<float> mf(g.config, cast_params<float>(m.params(), g.config));
  TensorNoise<float> noise(*in.noise, in.B, g.config.latent_dim);
  const RolloutOutput<float> of = rollout(mf, cast<float>(in.z0), cast<float>(in.actions), cast<float>(in.rw0), noise);
  RolloutOutput<double> o;
  o.B = of.B, o.H = of.H;
  o.z_trajectory = cast<double>(of.z_trajectory), o.momenta = cast<double>(of.momenta);
  o.chart_logits = cast<double>(of.chart_logits), o.jumped = of.jumped, o.phi_eff = cast<double>(of.phi_eff);
  o.hodge_conservative_ratio = cast<double>(of.hodge_conservative_ratio);
  o.hodge_solenoidal_ratio = cast<double>(of.hodge_solenoidal_ratio);
  o.hodge_harmonic_ratio = cast<double>(of.hodge_harmonic_ratio);
  o.hodge_harmonic_forces = cast<double>(of.hodge_harmonic_forces);
  o.router_weights_final = cast<double>(of.router_weights_final), o.energy_var = of.energy_var;
  return rollout_outputs(o, g.config, "output.");
}

TEST(CheckRollout, FloatPathAgreesAtFloat32AndNotAtFloat64) {
  for (const std::string name : {"tiny", "default", "v2/default"}) {
    const Golden g(name);
    const RolloutInputs in = read_rollout_inputs(g.io, g.config, g.name);
    const io::File f = float_outputs(g, in);
    const CheckReport whole = check::check_rollout(g.model(), in, f, opts(OtherDType::Float32, false));
    EXPECT_TRUE(whole.pass) << name << "\n" << check::format_report(whole);
    // Step-wise, the float outputs' own states restart each step: their local error is a float
    // step's, within the step-wise float tolerance.
    const CheckReport step = check::check_rollout(g.model(), in, f, opts(OtherDType::Float32, true));
    EXPECT_TRUE(step.pass) << name << "\n" << check::format_report(step);
    const CheckReport strict = check::check_rollout(g.model(), in, f, opts(OtherDType::Float64, false));
    EXPECT_FALSE(strict.pass) << name;
    EXPECT_GT(row(strict, "z_trajectory").eps_units, 1e3) << name;  // float rounding is ~1e9 float64 eps
  }
}

// One element of one tensor moved at one horizon step: the check names that step and operation.
TEST(CheckRollout, PerturbationIsPinnedToItsStepAndOperation) {
  const Golden g("default");
  const RolloutInputs in = read_rollout_inputs(g.io, g.config, g.name);
  const Index H = in.H, D = g.config.latent_dim;
  ASSERT_GE(H, 4);
  struct Case {
    std::string tensor;
    Index width, t;
    std::string operation;
  };
  for (const Case& c : {Case{"z_trajectory", D, 2, "the integrator's sub-steps (z)"},
                        Case{"chart_logits", g.config.num_charts, 1, "chart predictor (chart_logits)"},
                        Case{"phi_eff", 1, 3, "potential (phi_eff)"}}) {
    io::File f = outputs_of(g);
    Mat<double> x = g.get("output." + c.tensor);
    const Index b = 1, col = c.t * c.width;  // [B, H*W] layout
    x(b, col) += 1e-6 * std::max(1.0, std::abs(x(b, col)));
    f.tensors["output." + c.tensor] = io::from_matrix(x, g.shape("output." + c.tensor));
    for (bool stepwise : {false, true}) {
      const CheckReport r = check::check_rollout(g.model(), in, f, opts(OtherDType::Float64, stepwise));
      ASSERT_FALSE(r.pass) << c.tensor;
      ASSERT_TRUE(r.first);
      EXPECT_EQ(r.first->t, c.t) << c.tensor << (stepwise ? " step-wise" : " whole") << "\n" << check::format_report(r);
      EXPECT_EQ(r.first->operation, c.operation) << c.tensor;
      EXPECT_EQ(r.first->tensor, c.tensor);
      EXPECT_EQ(r.first->at, "b=1 t=" + std::to_string(c.t) + " i=0");
      EXPECT_FALSE(row(r, c.tensor).pass);
      EXPECT_TRUE(row(r, "hodge_harmonic_ratio").pass) << c.tensor;
    }
  }
  // Step-wise, a change that does not enter the next step's state (phi_eff is an output only)
  // fails at its own step alone; the whole rollout compares only, so the same holds there.
  io::File f = outputs_of(g);
  Mat<double> x = g.get("output.phi_eff");
  x(0, 3) += 1e-3;
  f.tensors["output.phi_eff"] = io::from_matrix(x, g.shape("output.phi_eff"));
  const CheckReport r = check::check_rollout(g.model(), in, f, opts(OtherDType::Float64, true));
  EXPECT_EQ(row(r, "phi_eff").failing, 1);
  EXPECT_TRUE(row(r, "z_trajectory").pass);
}

TEST(CheckRollout, WrongWeightsDisagree) {
  const Golden g("default");
  const RolloutInputs in = read_rollout_inputs(g.io, g.config, g.name);
  WorldModelParams<double> w = g.model().params();
  visit_params<double>(w, g.config, [](const std::string& name, Mat<double>& m, const std::vector<int64_t>&, ParamRole) {
    if (name.find("potential_net") != std::string::npos) m *= 1.001;
  });
  const WorldModel<double> wrong(g.config, w);
  for (bool stepwise : {false, true}) {
    const CheckReport r = check::check_rollout(wrong, in, outputs_of(g), opts(OtherDType::Float32, stepwise));
    EXPECT_FALSE(r.pass);
    ASSERT_TRUE(r.first);
    EXPECT_EQ(r.first->t, 0);
  }
}

// Router weights with a tie at the top (uniform): the jump decision at step 0 is a rounding-level
// coin toss, so another implementation that decided the other way is not failed for it; the
// same flip where the weights have a clear argmax is a failure.
TEST(CheckRollout, JumpFlipAtATieIsNotAFailure) {
  const Golden g("tiny");
  ASSERT_TRUE(g.config.use_jump);
  const WorldModel<double> m = g.model();
  for (bool tie : {true, false}) {
    RolloutInputs tin = read_rollout_inputs(g.io, g.config, g.name);
    if (tie) tin.rw0.setConstant(1.0 / double(g.config.num_charts));
    TensorNoise<double> noise(*tin.noise, tin.B, g.config.latent_dim);
    const RolloutOutput<double> mine = rollout(m, tin.z0, tin.actions, tin.rw0, noise);
    io::File f = rollout_outputs(mine, g.config, "output.");
    std::vector<int64_t> j = f.at("output.jumped").to_int64();
    j[0] = 1 - j[0];  // sample 0, step 0
    f.tensors["output.jumped"] = io::Tensor::from_int64(io::DType::U8, {tin.B, tin.H}, j);
    const CheckReport r = check::check_rollout(m, tin, f, opts(OtherDType::Float64, false));
    ASSERT_EQ(r.flips.size(), 1u);
    EXPECT_EQ(r.flips[0].b, 0);
    EXPECT_EQ(r.flips[0].t, 0);
    EXPECT_EQ(r.flips[0].within_rounding, tie) << check::format_report(r);
    EXPECT_EQ(r.pass, tie) << check::format_report(r);
    if (tie) {
      EXPECT_EQ(row(r, "jumped").excluded, tin.H);  // sample 0's later steps left out
    }
  }
}

TEST(CheckRollout, BadInputIsRefused) {
  const Golden g("default");
  RolloutInputs in = read_rollout_inputs(g.io, g.config, g.name);
  io::File f = outputs_of(g);
  f.tensors["output.momenta"] = io::from_matrix(Mat<double>::Zero(1, 3), {1, 3});
  EXPECT_THROW(check::check_rollout(g.model(), in, f, opts(OtherDType::Float64, false)), InputError);
  io::File none;
  EXPECT_THROW(check::check_rollout(g.model(), in, none, opts(OtherDType::Float64, false)), InputError);
  in.noise.reset();
  ASSERT_GT(g.config.T_c, 0);
  EXPECT_THROW(check::check_rollout(g.model(), in, outputs_of(g), opts(OtherDType::Float64, false)), InputError);
  EXPECT_THROW(check::parse_other_dtype("float16"), InputError);
}

}  // namespace
}  // namespace cwm::test
