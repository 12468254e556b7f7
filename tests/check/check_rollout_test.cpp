// check_rollout: the PyTorch implementation's own golden outputs agree with the oracle at float64
// (whole and step-wise), cwm's float path agrees at float32 and not at float64, a perturbation of
// one tensor at one step is named with its step and operation (and with sub-step traces, its
// sub-step), wrong weights disagree, and a jump decision flipped at a rounding-level tie is
// reported as such, not as a failure.
#include <gtest/gtest.h>

#include "check/check_rollout.hpp"
#include "check/substep_trace.hpp"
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
  return rollout_outputs(check::widen(of), g.config, "output.");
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

// The oracle's (or its float path's) outputs with sub-step traces trace.z, trace.p [H, S, B, D].
template <class T>
io::File outputs_with_trace(const Golden& g, const RolloutInputs& in) {
  const WorldModel<double> md = g.model();
  const WorldModel<T> m(g.config, cast_params<T>(md.params(), g.config));
  const Index S = g.config.n_refine_steps * static_cast<Index>(seed_scheme().steps.size());
  check::SubStepTrace trace(in.H, S, in.B, g.config.latent_dim);
  check::TraceRecorder<T> recorder(trace);
  TensorNoise<T> noise(*in.noise, in.B, g.config.latent_dim);
  const RolloutOutput<T> o =
      rollout(m, cast<T>(in.z0), cast<T>(in.actions), cast<T>(in.rw0), noise, seed_scheme(), std::nullopt, recorder);
  io::File f = rollout_outputs(check::widen(o), g.config, "output.");
  const std::vector<int64_t> shape{in.H, S, in.B, g.config.latent_dim};
  f.tensors[check::kTraceZ] = io::Tensor::from_doubles(io::DType::F64, shape, trace.z);
  f.tensors[check::kTraceP] = io::Tensor::from_doubles(io::DType::F64, shape, trace.p);
  return f;
}

// A port that departs at one sub-step (here: its O step of horizon step 2 moves one coordinate of
// p, and everything after it in that step carries the change) is named down to that sub-step, in
// whole and step-wise mode; the oracle's own traces and the float path's agree.
TEST(CheckRollout, SubStepTracesNameTheSubStep) {
  for (const std::string name : {"default", "v2/default"}) {
    const Golden g(name);
    const RolloutInputs in = read_rollout_inputs(g.io, g.config, g.name);
    const Index H = in.H, B = in.B, D = g.config.latent_dim, N = g.config.n_refine_steps;
    const Index L = static_cast<Index>(seed_scheme().steps.size()), S = N * L;
    ASSERT_GE(H, 3);
    ASSERT_EQ(seed_scheme().steps[4].op, 'O');
    const io::File exact = outputs_with_trace<double>(g, in);
    for (bool stepwise : {false, true}) {
      const CheckReport ok = check::check_rollout(g.model(), in, exact, opts(OtherDType::Float64, stepwise));
      EXPECT_TRUE(ok.pass) << name << "\n" << check::format_report(ok);
      EXPECT_EQ(row(ok, "trace.z").compared, H * S * B * D);
      const CheckReport f32 = check::check_rollout(g.model(), in, outputs_with_trace<float>(g, in), opts(OtherDType::Float32, stepwise));
      EXPECT_TRUE(f32.pass) << name << "\n" << check::format_report(f32);
    }
    // The departure: sub-step s0 = L + 4 (the O of the second BAOAB step when N > 1, else of the
    // first) of horizon step 2, sample 1, coordinate 0 of p; later sub-steps of the step and the
    // step's outputs carry it.
    const Index t0 = 2, s0 = (N > 1 ? L : 0) + 4, b0 = 1;
    io::File f = exact;
    std::vector<double> p = f.at(check::kTraceP).to_doubles();
    for (Index s = s0; s < S; ++s) p[size_t(((t0 * S + s) * B + b0) * D)] += 1e-6;
    f.tensors[check::kTraceP] = io::Tensor::from_doubles(io::DType::F64, f.at(check::kTraceP).shape, p);
    Mat<double> momenta = io::as_matrix(f.at("output.momenta"), "momenta", {B, H, D});  // [B, H*D]
    momenta(b0, t0 * D) += 1e-6;
    f.tensors["output.momenta"] = io::from_matrix(momenta, f.at("output.momenta").shape);
    for (bool stepwise : {false, true}) {
      const CheckReport r = check::check_rollout(g.model(), in, f, opts(OtherDType::Float64, stepwise));
      ASSERT_FALSE(r.pass);
      ASSERT_TRUE(r.first);
      EXPECT_EQ(r.first->t, t0) << check::format_report(r);
      EXPECT_EQ(r.first->substep, s0) << check::format_report(r);
      EXPECT_EQ(r.first->letter, 'O');
      EXPECT_EQ(r.first->tensor, "trace.p");
      EXPECT_EQ(r.first->at, "b=1 t=2 s=" + std::to_string(s0) + " i=0");
      EXPECT_EQ(r.first->operation, "the integrator's " + check::substep_name(seed_scheme(), N, s0));
      EXPECT_TRUE(row(r, "trace.z").pass || stepwise) << check::format_report(r);  // whole: z is untouched
      EXPECT_NE(check::format_report(r).find("first departure: horizon step 2, the integrator's sub-step " +
                                             std::to_string(s0) + " (O"),
                std::string::npos)
          << check::format_report(r);
    }
  }
  EXPECT_EQ(check::substep_name(seed_scheme(), 1, 4), "sub-step 4 (O)");
  EXPECT_EQ(check::substep_name(seed_scheme(), 3, 11), "sub-step 11 (O; letter 4 of BAOAB step 1 of 3)");
}

// Without traces nothing changes: no trace rows, no sub-step named; half a trace or a wrong shape
// is refused.
TEST(CheckRollout, TracesAreOptional) {
  const Golden g("default");
  const RolloutInputs in = read_rollout_inputs(g.io, g.config, g.name);
  io::File f = outputs_of(g);
  Mat<double> x = g.get("output.z_trajectory");
  x(1, 2 * g.config.latent_dim) += 1e-6;
  f.tensors["output.z_trajectory"] = io::from_matrix(x, g.shape("output.z_trajectory"));
  const CheckReport r = check::check_rollout(g.model(), in, f, opts(OtherDType::Float64, false));
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->substep, -1);
  EXPECT_EQ(r.first->operation, "the integrator's sub-steps (z)");
  for (const auto& row : r.rows) EXPECT_EQ(row.name.rfind("trace.", 0), std::string::npos);
  io::File half = outputs_with_trace<double>(g, in);
  half.tensors.erase(check::kTraceP);
  EXPECT_THROW(check::check_rollout(g.model(), in, half, opts(OtherDType::Float64, false)), InputError);
  io::File wrong = outputs_with_trace<double>(g, in);
  wrong.tensors[check::kTraceP] = io::from_matrix(Mat<double>::Zero(2, 2), {2, 2});
  EXPECT_THROW(check::check_rollout(g.model(), in, wrong, opts(OtherDType::Float64, false)), InputError);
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
