// Where the reference computation itself overflows (valid inputs, weights that drive the
// potential to ~1e200 so that the energy's variance is not a double), `cwm rollout` stops with
// one named line and a nonzero exit and writes nothing, instead of an output file full of Inf
// (model/rollout_finite.hpp; tests/python/test_non_finite.py checks the Python module's message).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "io/safetensors.hpp"
#include "model/rollout_finite.hpp"
#include "support/clean_failure.hpp"
#include "support/run.hpp"

namespace cwm::test {
namespace {

// The tiny golden model with the potential's value-attention weights scaled by 1e200 (not a
// spectrally normalised layer, so the scale reaches phi).
io::File overflowing_weights() {
  io::File f = io::read(std::string(CWM_GOLDEN_DIR) + "/tiny.weights.safetensors");
  io::Tensor& t = f.tensors.at("potential_net.v_critic_attn.value.weight");
  std::vector<double> v = t.to_doubles();
  for (double& x : v) x *= 1e200;
  t = io::Tensor::from_doubles(t.dtype, t.shape, v);
  return f;
}

TEST(RolloutNonFinite, TheCliStopsWithOneNamedLineAndNoOutput) {
  Scratch s("rollout_non_finite");
  io::write_atomic(s / "w.safetensors", overflowing_weights());
  const auto r = run_cwm("rollout --weights " + (s / "w.safetensors") + " --inputs " + std::string(CWM_GOLDEN_DIR) +
                             "/tiny.io.safetensors --out " + (s / "out.safetensors"),
                         s.dir);
  expect_clean_failure(r, "rollout: the reference computation produced a non-finite", s / "out.safetensors");
  EXPECT_NE(r.err.find("no output written"), std::string::npos) << r.err;
}

// The reference's own NaN: energy_var is the unbiased variance over the N sub-steps of a
// horizon step, 0/0 when the model has n_refine_steps = 1 (PyTorch's var() gives NaN there too).
TEST(RolloutNonFinite, OneRefinementStepMakesTheReferencesEnergyVarianceNaN) {
  Scratch s("rollout_n1");
  std::ofstream(s / "config.json") << R"({"latent_dim": 4, "action_dim": 2, "num_charts": 3, "d_model": 8, "n_refine_steps": 1})";
  ASSERT_EQ(run_cwm("init --config " + (s / "config.json") + " --seed 3 --out " + (s / "w.safetensors"), s.dir).code, 0);
  ASSERT_EQ(run_cwm("sample-inputs --weights " + (s / "w.safetensors") + " --batch 4 --horizon 3 --out " + (s / "in.safetensors"), s.dir).code, 0);
  const auto r = run_cwm("rollout --weights " + (s / "w.safetensors") + " --inputs " + (s / "in.safetensors") + " --out " +
                             (s / "out.safetensors"),
                         s.dir);
  expect_clean_failure(r, "rollout: the reference computation produced a non-finite energy_var", s / "out.safetensors");
}

TEST(RolloutNonFinite, FiniteOutputsPassAndEachOutputIsChecked) {
  RolloutOutput<double> o;
  o.B = 1, o.H = 2;
  for (Mat<double>* m : {&o.z_trajectory, &o.momenta, &o.hodge_harmonic_forces}) m->setZero(1, 2 * 3);
  o.chart_logits.setZero(1, 2 * 4);
  for (Mat<double>* m : {&o.phi_eff, &o.hodge_conservative_ratio, &o.hodge_solenoidal_ratio, &o.hodge_harmonic_ratio})
    m->setZero(1, 2);
  o.router_weights_final.setConstant(1, 4, 0.25);
  EXPECT_NO_THROW(require_finite_rollout(o));
  o.momenta(0, 4) = std::numeric_limits<double>::infinity();  // t = 1, d = 1
  try {
    require_finite_rollout(o);
    ADD_FAILURE() << "an Inf momentum passed";
  } catch (const NonFiniteRolloutError& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite momenta (inf at b=0, t=1)"), std::string::npos) << e.what();
  }
  o.momenta(0, 4) = 0, o.energy_var = std::nan("");
  EXPECT_THROW(require_finite_rollout(o), NonFiniteRolloutError);
}

}  // namespace
}  // namespace cwm::test
