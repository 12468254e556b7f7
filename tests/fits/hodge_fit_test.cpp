// The Helmholtz-Hodge fit (integrators/fits): the basis is what its comments claim (closed-form
// gradients equal Jet derivatives, S is divergence-free and tangential), fields that lie in the
// basis are decomposed into their known parts to 1e-6, a harmonic field ends up in the residual,
// and non-polynomial fields converge as the degree grows.
#include <ceres/jet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>
#include <vector>

#include "integrators/fields/field_spec.hpp"
#include "integrators/fits/ball_sampling.hpp"
#include "integrators/fits/hodge_fit.hpp"
#include "integrators/fits/monomials.hpp"
#include "integrators/fits/test_fields.hpp"

namespace cwm::fits {
namespace {

using ::testing::HasSubstr;

double rms(const Mat<double>& m) { return std::sqrt(m.squaredNorm() / double(m.rows())); }

TEST(Monomials, CountOrderAndDerivatives) {
  EXPECT_EQ(MonomialSet(16, 2).size(), 153);
  EXPECT_EQ(MonomialSet(3, 4).size(), 35);
  EXPECT_EQ(MonomialSet(5, -1).size(), 0);
  EXPECT_EQ(monomial_count(16, 3), 969);
  const MonomialSet s(3, 3);
  for (Index k = 1; k < s.size(); ++k) EXPECT_GE(s.total_degree(k), s.total_degree(k - 1));
  // Jet derivatives of the values equal the stored exact derivatives.
  using J = ceres::Jet<double, 3>;
  const double x[3] = {0.3, -0.7, 0.45};
  std::vector<J> xj(3);
  for (int i = 0; i < 3; ++i) xj[size_t(i)] = J(x[i], i);
  std::vector<J> mj(size_t(s.size()));
  std::vector<double> m(size_t(s.size())), dm(size_t(s.size() * 3));
  s.values(xj.data(), mj.data());
  s.values(x, m.data());
  s.gradients(m.data(), dm.data());
  for (Index k = 0; k < s.size(); ++k)
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(mj[size_t(k)].v[i], dm[size_t(k * 3 + i)], 1e-14) << s.text(k);
  EXPECT_EQ(s.text(0), "1");
  EXPECT_THROW(MonomialSet(64, 12), InputError);
}

TEST(BallSampling, UniformRadiusLawAndDeterminism) {
  const int D = 3;
  const Mat<double> z = sample_ball(20000, D, 0.8, 7);
  EXPECT_LT(z.rowwise().norm().maxCoeff(), 0.8);
  // E|z|^2 = D rho^2 / (D + 2) for the uniform ball; standard error ~ 0.2 / sqrt(N).
  EXPECT_NEAR(z.rowwise().squaredNorm().mean(), D * 0.64 / (D + 2), 5e-3);
  EXPECT_NEAR(z.col(1).mean(), 0.0, 1e-2);
  const Mat<double> head = sample_ball(10, D, 0.8, 7);
  EXPECT_EQ(head, z.topRows(10));                        // rows depend only on (seed, stream, row)
  EXPECT_NE(sample_ball(10, D, 0.8, 7, 1), head);        // another stream, other points
  EXPECT_THROW(sample_ball(0, D, 0.8, 7), InputError);
}

TEST(HodgeBasis, ClosedFormGradientsAreJetDerivatives) {
  using J = ceres::Jet<double, 4>;
  for (PotentialBoundary bc : {PotentialBoundary::Dirichlet, PotentialBoundary::Free}) {
    const HodgeBasis b(4, 3, 2, 0.9, bc);
    const double z[4] = {0.2, -0.4, 0.1, 0.5};
    std::vector<J> zj(4);
    for (int i = 0; i < 4; ++i) zj[size_t(i)] = J(z[i], i);
    std::vector<J> pj(size_t(b.phi_size())), sj(size_t(b.curl_monomials()));
    b.potential_functions(zj.data(), pj.data());
    b.stream_functions(zj.data(), sj.data());
    std::vector<double> gp(size_t(b.phi_size() * 4)), gs(size_t(b.curl_monomials() * 4));
    b.features(z, gp.data(), gs.data());
    for (Index k = 0; k < b.phi_size(); ++k)
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(pj[size_t(k)].v[i], gp[size_t(k * 4 + i)], 1e-13);
    for (Index k = 0; k < b.curl_monomials(); ++k)
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(sj[size_t(k)].v[i], gs[size_t(k * 4 + i)], 1e-13);
  }
}

TEST(HodgeBasis, SolenoidalPartIsDivergenceFreeAndTangential) {
  const HodgeBasis b(4, 1, 3, 0.8);
  Vec<double> c(b.curl_size());
  for (Index k = 0; k < c.size(); ++k) c(k) = std::sin(1.7 * double(k) + 0.3);
  const Mat<double> z = sample_ball(50, 4, 0.8, 3);
  Mat<double> g, s;
  b.evaluate(z, Vec<double>::Zero(b.phi_size()), c, g, s);
  ASSERT_GT(rms(s), 0.1);
  EXPECT_LT(b.numeric_divergence(z, c).cwiseAbs().maxCoeff(), 1e-7 * rms(s) / 1e-1);
  // On the sphere |z| = rho, S . z = 0 and Phi = 0.
  Mat<double> zs = z.rowwise().normalized() * 0.8;
  b.evaluate(zs, Vec<double>::Ones(b.phi_size()), c, g, s);
  EXPECT_LT((s.array() * zs.array()).rowwise().sum().abs().maxCoeff(), 1e-12);
  EXPECT_LT(b.potential(zs, Vec<double>::Ones(b.phi_size())).cwiseAbs().maxCoeff(), 1e-12);
}

// A field whose parts are known exactly: the fit's fractions must equal the known ones to 1e-6
// and its residual must vanish.
struct Known {
  std::string spec;       // the full field
  std::string cons_spec;  // its conservative part ("" for none)
  std::string sol_spec;   // its solenoidal part
};

Mat<double> force_of(const std::string& spec, const Mat<double>& z) {
  if (spec.empty()) return Mat<double>::Zero(z.rows(), z.cols());
  const auto f = fields::make_field<double>(spec, int(z.cols()));
  FieldValues<double> v;
  f->evaluate(z, v);
  return v.force;
}

void expect_known_fractions(const Known& k, int D, const HodgeFitOptions& o) {
  SCOPED_TRACE(k.spec + " D=" + std::to_string(D) + " degrees " + std::to_string(o.phi_degree) + "/" +
               std::to_string(o.curl_degree) + " " + boundary_name(o.boundary));
  const auto field = fields::make_field<double>(k.spec, D);
  const HodgeFitResult r = fit_hodge(field_part(*field, FieldPart::Force), D, o);
  for (const auto& [z, fr] : {std::pair{r.z, r.fit}, std::pair{sample_ball(o.samples, D, o.radius, o.seed, 1), r.holdout}}) {
    const Mat<double> f = force_of(k.spec, z);
    const double nf = rms(f);
    EXPECT_NEAR(fr.conservative, rms(force_of(k.cons_spec, z)) / nf, 1e-6);
    EXPECT_NEAR(fr.solenoidal, rms(force_of(k.sol_spec, z)) / nf, 1e-6);
    EXPECT_LT(fr.residual, 1e-6);
  }
  EXPECT_TRUE(r.converged) << r.termination;
}

TEST(HodgeFit, RecoversExactInBasisDecompositions) {
  register_test_fields<double>();
  HodgeFitOptions o;
  o.samples = 300;
  o.ridge = 1e-12;
  // Dirichlet potential: omega^2 z = grad(-omega^2 rho^2 w / 2) and s A z are degree-0 terms.
  const Known lin{"harmonic:omega=1.5+rotation-force:s=2+rotation-force:s=0.7,i=1,j=2", "harmonic:omega=1.5",
                  "rotation-force:s=2+rotation-force:s=0.7,i=1,j=2"};
  for (auto [p, q] : {std::pair{0, 0}, std::pair{2, 2}}) {
    o.phi_degree = p, o.curl_degree = q;
    expect_known_fractions(lin, 3, o);
  }
  o.phi_degree = 1, o.curl_degree = 1;
  expect_known_fractions(lin, 5, o);
  // Free potential: a quartic double well and a uniform force are gradients of degree-4 and
  // degree-1 polynomials.
  o.boundary = PotentialBoundary::Free;
  o.phi_degree = 4, o.curl_degree = 0;
  expect_known_fractions({"double-well:a=2,b=0.4+uniform-force:c=0.5,k=1+rotation-force:s=1.5",
                          "double-well:a=2,b=0.4+uniform-force:c=0.5,k=1", "rotation-force:s=1.5"},
                         3, o);
}

TEST(HodgeFit, UniformFieldIsTheHarmonicResidualOfTheDirichletDecomposition) {
  register_test_fields<double>();
  const auto field = fields::make_field<double>("uniform-force:c=1,k=0", 2);
  HodgeFitOptions o;
  o.samples = 4000;
  o.phi_degree = 3, o.curl_degree = 3;
  const HodgeFitResult r = fit_hodge(field_part(*field, FieldPart::Force), 2, o);
  // Only sampling error (the parts are orthogonal in L^2, not on a finite point set) leaks into the basis.
  EXPECT_GT(r.holdout.residual, 0.97);
  EXPECT_LT(r.holdout.conservative, 0.15);
  EXPECT_LT(r.holdout.solenoidal, 0.15);
  EXPECT_NEAR(r.holdout.sum_of_squares(), 1.0, 0.05);
}

// Held-out fractions for the even degrees 2, 4, .., max_degree of both parts (the fields below are
// radial profiles times z or A z, which odd degrees do not improve).
std::vector<HodgeFractions> sweep(const std::string& spec, int D, int max_degree) {
  const auto field = fields::make_field<double>(spec, D);
  std::vector<HodgeFractions> out;
  HodgeFitOptions o;
  o.samples = 1500;
  for (int p = 2; p <= max_degree; p += 2) {
    o.phi_degree = o.curl_degree = p;
    out.push_back(fit_hodge(field_part(*field, FieldPart::Force), D, o).holdout);
  }
  return out;
}

TEST(HodgeFit, NonPolynomialFieldsConvergeWithDegree) {
  register_test_fields<double>();
  // The hyperbolic drive: radial, so conservative; its direction z/|z| is not smooth at 0.
  const auto drive = sweep("hyperbolic-drive:alpha=0.5", 2, 8);
  // A vortex s A z / (1 - |z|^2): divergence-free, tangential, analytic in the unit ball.
  const auto vortex = sweep("vortex-force:s=1", 2, 8);
  // Measured (N = 1500, seed 0): drive residual 0.177, 0.056, 0.056, 0.036; vortex 0.154, 0.061,
  // 0.024, 0.0097 (the vortex's stream function -log(1 - |z|^2) / 2 is analytic beyond rho: geometric).
  for (size_t k = 1; k < drive.size(); ++k) {
    EXPECT_LT(drive[k].residual, drive[k - 1].residual * 1.01) << "degree " << 2 * k + 2;
    EXPECT_LT(vortex[k].residual, 0.6 * vortex[k - 1].residual) << "degree " << 2 * k + 2;
  }
  EXPECT_LT(drive.back().residual, 0.25 * drive.front().residual);
  EXPECT_LT(drive.back().residual, 0.05);
  EXPECT_NEAR(drive.back().conservative, 1.0, 0.01);
  EXPECT_LT(drive.back().solenoidal, 0.01);
  EXPECT_LT(vortex.back().residual, 0.015);
  EXPECT_NEAR(vortex.back().solenoidal, 1.0, 0.01);
  EXPECT_LT(vortex.back().conservative, 0.01);
}

TEST(HodgeFit, LinearSolverChoiceAndErrors) {
  EXPECT_EQ(choose_linear_solver(100, 100), ceres::DENSE_QR);
  EXPECT_EQ(choose_linear_solver(969, 969), ceres::DENSE_NORMAL_CHOLESKY);  // potential only: dense rows
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    EXPECT_EQ(choose_linear_solver(2057, 272), ceres::SPARSE_NORMAL_CHOLESKY);  // D = 16, degrees 1/1
  }
  const auto f = fields::make_field<double>("harmonic", 3);
  HodgeFitOptions o;
  o.samples = 0;
  EXPECT_THROW(fit_hodge(field_part(*f, FieldPart::Force), 3, o), InputError);
  o.samples = 50;
  o.radius = 1.2;
  EXPECT_THAT([&] { fit_hodge(field_part(*f, FieldPart::Force), 3, o); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("radius")));
  o.radius = 0.9;
  o.linear_solver = "NO_SUCH_SOLVER";
  EXPECT_THROW(fit_hodge(field_part(*f, FieldPart::Force), 3, o), InputError);
  EXPECT_THROW(parse_field_part("torque"), InputError);
  EXPECT_THROW(parse_boundary("neumann"), InputError);
}

// The studies' sweeps make Hodge targets on worker threads: the first calls may race. Before the
// fix two of them both registered "rotation-force" and one threw "already registered". (float:
// a scalar no other test of this executable registers, so its first call is the race.)
TEST(HodgeTestFields, RegistrationIsSafeFromManyThreadsAtOnce) {
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < 8; ++t)
    threads.emplace_back([&] {
      try {
        register_test_fields<float>();
      } catch (...) {
        ++failures;
      }
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  for (const char* name : {"rotation-force", "vortex-force", "uniform-force"})
    EXPECT_EQ(fields::field_registry<float>().count(name), 1u) << name;
  register_test_fields<float>();  // later calls do nothing
}

}  // namespace
}  // namespace cwm::fits
