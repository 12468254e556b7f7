// The conservativity defect of the potential net (integrators/fits/conservativity_defect.hpp):
// the forward-mode Jet gradient of Phi_eff equals central differences, a model whose force head is
// the analytic drive alone has zero defect, and the golden models' learned heads are far from
// gradients of their potential. Also the fixed-context model field used by the Hodge fits.
#include <gtest/gtest.h>

#include <cmath>

#include "integrators/fits/ball_sampling.hpp"
#include "integrators/fits/conservativity_defect.hpp"
#include "integrators/fits/hodge_fit.hpp"
#include "integrators/fits/model_targets.hpp"
#include "support/golden.hpp"

namespace cwm::fits {
namespace {

// Central differences of Phi_eff, one coordinate at a time.
Mat<double> numeric_phi_gradient(const WorldModel<double>& m, const Mat<double>& z, const Mat<double>& rw, double h) {
  Mat<double> g(z.rows(), z.cols()), f, pp, pm;
  for (Index k = 0; k < z.cols(); ++k) {
    Mat<double> zp = z, zm = z;
    zp.col(k).array() += h;
    zm.col(k).array() -= h;
    m.potential(zp, rw, f, pp);
    m.potential(zm, rw, f, pm);
    g.col(k) = (pp - pm) / (2 * h);
  }
  return g;
}

TEST(ConservativityDefect, JetGradientMatchesFiniteDifferences) {
  for (const char* name : {"tiny", "default", "boundary"}) {
    SCOPED_TRACE(name);
    const test::Golden g(name);
    const WorldModel<double> m = g.model();
    const int D = g.config.latent_dim;
    // Radii in (0.05, 0.9): away from the origin, where U = -2 atanh |z| has a kink.
    Mat<double> z = sample_ball(12, D, 0.85, 11);
    for (Index b = 0; b < z.rows(); ++b) z.row(b) *= (0.05 + z.row(b).norm()) / z.row(b).norm();
    const Mat<double> rw = chart_weights_row(g.config.num_charts, -1).replicate(z.rows(), 1);
    const Mat<double> jet = phi_eff_gradient(m, z, rw);
    const Mat<double> fd = numeric_phi_gradient(m, z, rw, 1e-6);
    EXPECT_LT((jet - fd).cwiseAbs().maxCoeff(), 1e-7 * std::max(1.0, fd.cwiseAbs().maxCoeff()));
  }
}

TEST(ConservativityDefect, PureDriveModelIsConservative) {
  const test::Golden g("tiny");
  ModelConfig c = g.config;
  c.alpha_potential = 1.0;  // force = dU, Phi = U: the learned heads drop out
  c.gamma_risk = 0.0;
  const WorldModel<double> m(c, params_from_state_dict(g.weights, c, "tiny"));
  const Mat<double> z = sample_ball(200, c.latent_dim, 0.9, 5);
  const ConservativityDefect d = conservativity_defect(m, z, chart_weights_row(c.num_charts, 1));
  EXPECT_GT(d.force_rms, 1.0);
  EXPECT_LT(d.defect, 1e-12);
}

TEST(ConservativityDefect, GoldenLearnedHeadsAreNotGradients) {
  for (const char* name : {"tiny", "default"}) {
    SCOPED_TRACE(name);
    const test::Golden g(name);
    const WorldModel<double> m = g.model();
    const Mat<double> z = sample_ball(300, g.config.latent_dim, 0.9, 2);
    const ConservativityDefect d = conservativity_defect(m, z, chart_weights_row(g.config.num_charts, -1));
    EXPECT_EQ(d.samples, 300);
    EXPECT_GT(d.defect, 1e-3);
    EXPECT_LT(d.defect, d.defect_learned);  // the drive adds an exactly conservative part
    EXPECT_GT(d.defect_learned, 0.1);       // independent heads: the mismatch is as large as the learned force
    EXPECT_TRUE(std::isfinite(d.defect_learned));
  }
}

TEST(FixedContextModelField, EvaluatesLikeTheModelFieldWithReplicatedContext) {
  const test::Golden g("tiny");
  const WorldModel<double> m = g.model();
  const Mat<double> z = g.get("probe.z"), a = g.get("probe.action").topRows(1), rw = g.get("probe.rw").topRows(1);
  const FixedContextModelField<double> f(m, rw, a);
  WorldModelField<double> ref(m);
  ref.set_context(rw.replicate(z.rows(), 1), a.replicate(z.rows(), 1));
  FieldValues<double> got, want;
  f.evaluate(z, got);
  ref.evaluate(z, want);
  EXPECT_EQ(got.force, want.force);
  EXPECT_EQ(got.control, want.control);
  EXPECT_THROW(FixedContextModelField<double>(m, rw, Mat<double>::Zero(1, 1)), InputError);
  EXPECT_THROW(chart_weights_row(3, 3), InputError);
  // The drive-free part of the force head subtracts exactly alpha dU.
  const VectorField learned = without_drive(field_part(f, FieldPart::Force), 3, g.config.alpha_potential);
  const Mat<double> diff = got.force - learned(z);
  EXPECT_LT((diff - fields::HyperbolicDriveField<double>(3, g.config.alpha_potential).gradient(z)).cwiseAbs().maxCoeff(), 1e-15);
}

}  // namespace
}  // namespace cwm::fits
