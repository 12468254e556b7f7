// exact_force_terms and the field `world-model:force=exact`: the force is the gradient of
// phi = Phi_eff to rounding (against ceres::Jet forward mode of the model's own phi), it differs
// from the direct heads (so the check is not vacuous), and the field variant reproduces it. For
// models of both reference versions.
#include <gtest/gtest.h>

#include "grad/exact_force.hpp"
#include "integrators/fields/field_spec.hpp"
#include "grad/world_model_spec.hpp"
#include "integrators/fits/conservativity_defect.hpp"
#include "support/golden.hpp"

namespace cwm::test {
namespace {

class ExactForce : public ::testing::TestWithParam<std::string> {
 protected:
  Golden g{GetParam()};
  WorldModel<double> m = g.model();
  Mat<double> z = g.get("probe.z"), rw = g.get("probe.rw");
};

// d phi / dz by forward mode (ceres::Jet through the model's own phi).
Mat<double> jet_gradient_of_phi(const WorldModel<double>& m, const Mat<double>& z, const Mat<double>& rw) {
  return fits::phi_eff_gradient(m, z, rw);
}

double worst_relative(const Mat<double>& a, const Mat<double>& b) {
  return ((a - b).array().abs() / b.array().abs().max(1.0)).maxCoeff();
}

TEST_P(ExactForce, IsTheGradientOfPhi) {
  const ForceTerms<double> exact = grad::exact_force_terms(m, z, rw), direct = m.force_terms(z, rw);
  const Mat<double> gphi = jet_gradient_of_phi(m, z, rw);
  EXPECT_LE(worst_relative(exact.force, gphi), 1e-12) << g.name;
  EXPECT_LE(worst_relative(exact.phi, direct.phi), 0.0) << "phi is the same scalar in both";
  EXPECT_GT((direct.force - exact.force).cwiseAbs().maxCoeff(), 1e-4) << "the direct heads are not the gradient";
  // The conservativity defect of fit-hodge --part exact vanishes to rounding; the direct heads' does not.
  EXPECT_LE(fits::conservativity_defect(m, z, rw, true).defect, 1e-12);
  EXPECT_GT(fits::conservativity_defect(m, z, rw).defect, 1e-3);
}

TEST_P(ExactForce, FieldVariantIsTheExactForce) {
  fields::install_world_model_field<double>();
  const int D = m.config().latent_dim, K = m.config().num_charts;
  const std::string w = golden_path(g.name, "weights");
  const auto exact = fields::make_field<double>("world-model:weights=" + w + ",chart=1,force=exact", D);
  const auto direct = fields::make_field<double>("world-model:weights=" + w + ",chart=1", D);
  EXPECT_EQ(exact->name(), "world-model:chart=1,action=0,force=exact");
  Mat<double> one_hot = Mat<double>::Zero(z.rows(), K);
  one_hot.col(1).setOnes();
  FieldValues<double> ve, vd;
  exact->evaluate(z, ve);
  direct->evaluate(z, vd);
  EXPECT_LE(worst_relative(ve.force, grad::exact_force_terms(m, z, one_hot).force), 0.0);
  EXPECT_LE(worst_relative(ve.force, jet_gradient_of_phi(m, z, one_hot)), 1e-12);
  EXPECT_LE(worst_relative(ve.phi, vd.phi), 0.0);
  EXPECT_LE(worst_relative(ve.control, vd.control), 0.0);
  EXPECT_THROW(fields::make_field<double>("world-model:weights=" + w + ",force=gradient", D), InputError);
}

INSTANTIATE_TEST_SUITE_P(V1, ExactForce, ::testing::Values("tiny", "default", "boundary", "risk/risk"), golden_test_name);
INSTANTIATE_TEST_SUITE_P(V2, ExactForce, ::testing::ValuesIn(golden_v2_cases()), golden_test_name);

}  // namespace
}  // namespace cwm::test
