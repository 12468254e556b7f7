// Continuous models (integrators/reference/continuous_model.hpp) and the reference solvers
// (solvers.hpp): the Hamiltonian right-hand side is Hamilton's equations of H, the five solvers
// agree with each other on every analytic field, model and metric, H is conserved where it must
// be, and bad input or a failing right-hand side gives clear errors.
#include "integrators/fields/field_spec.hpp"
#include "integrators/reference/continuous_model.hpp"
#include "integrators/reference/solvers.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <random>
#include <string>
#include <tuple>
#include <vector>

namespace cwm::reference {
namespace {

using ::testing::HasSubstr;

constexpr double kTol = 1e-12;  // rtol = atol for every reference solve

// B points with |z_b| spread over [r_min, r_max] and momenta of norm p_norm, directions random.
void initial_state(Index B, int D, double r_min, double r_max, double p_norm, unsigned seed, Mat<double>& z,
                   Mat<double>& p) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01;
  z.resize(B, D);
  p.resize(B, D);
  for (Index b = 0; b < B; ++b) {
    for (int k = 0; k < D; ++k) {
      z(b, k) = n01(rng);
      p(b, k) = n01(rng);
    }
    const double r = B == 1 ? r_max : r_min + (r_max - r_min) * double(b) / double(B - 1);
    z.row(b) *= r / z.row(b).norm();
    p.row(b) *= p_norm / p.row(b).norm();
  }
}

// The global error each solver reaches over t ~ 1-2 at rtol = atol = 1e-12: the high-order
// methods stay near 1e-11; BDF (order <= 5) needs many more steps and accumulates a few 1e-10.
double expected_accuracy(const std::string& solver) { return solver == "cvode-bdf" ? 5e-10 : 1e-10; }

double max_abs_diff(const Mat<double>& a, const Mat<double>& b) { return (a - b).lpNorm<Eigen::Infinity>(); }

TEST(ContinuousModel, ParsesNames) {
  EXPECT_EQ(parse_model_kind("stated"), ModelKind::stated);
  EXPECT_EQ(parse_model_kind("hamiltonian"), ModelKind::hamiltonian);
  EXPECT_EQ(parse_metric("poincare"), MetricKind::poincare);
  EXPECT_EQ(parse_metric("flat"), MetricKind::flat);
  EXPECT_EQ(to_string(ModelKind::stated), "stated");
  EXPECT_EQ(to_string(MetricKind::flat), "flat");
  try {
    parse_model_kind("lagrangian");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'lagrangian'"));
  }
  EXPECT_THROW(parse_metric("euclid"), InputError);
}

// The hamiltonian model with gamma = 0, no curl and a conservative field is exactly
// dz/dt = dH/dp, dp/dt = -dH/dz: checked against central differences of H, which pins down the
// sign of the geodesic term +1/2 (1 - |z|^2) |p|^2 z.
TEST(ContinuousModel, HamiltonianRightHandSideIsHamiltonsEquations) {
  const int D = 5;
  for (const char* spec : {"harmonic:omega=1.3", "hyperbolic-drive", "double-well+harmonic"})
    for (MetricKind metric : {MetricKind::poincare, MetricKind::flat}) {
      SCOPED_TRACE(std::string(spec) + " " + to_string(metric));
      const auto field = fields::make_field<double>(spec, D);
      const ContinuousModel model(*field, {ModelKind::hamiltonian, metric, 0.0, 1.0});
      Mat<double> z, p, dz, dp;
      initial_state(4, D, 0.2, 0.7, 1.1, 5u, z, p);
      model.rhs(z, p, dz, dp);
      const double h = 1e-6;
      for (int k = 0; k < D; ++k) {
        Mat<double> zp = z, zm = z, pp = p, pm = p;
        zp.col(k).array() += h;
        zm.col(k).array() -= h;
        pp.col(k).array() += h;
        pm.col(k).array() -= h;
        const Vec<double> dHdz = (model.energy(zp, p) - model.energy(zm, p)) / (2 * h);
        const Vec<double> dHdp = (model.energy(z, pp) - model.energy(z, pm)) / (2 * h);
        EXPECT_LE((dz.col(k) - dHdp).lpNorm<Eigen::Infinity>(), 1e-8) << "k=" << k;
        EXPECT_LE((dp.col(k) + dHdz).lpNorm<Eigen::Infinity>(), 1e-8) << "k=" << k;
      }
    }
}

TEST(ContinuousModel, TermsAsDocumented) {
  const int D = 3;
  const auto field = fields::make_field<double>("harmonic:omega=2+rank2-curl:s=3", D);
  Mat<double> z(1, D), p(1, D), dz, dp;
  z << 0.3, 0.4, 0.0;  // |z|^2 = 0.25, g = (0.75 / 2)^2
  p << 1.0, -2.0, 0.5;
  const double g = 0.375 * 0.375, gamma = 0.7, beta = 0.4;
  RowVec<double> F_p(3);
  F_p << 3 * -2.0, -3 * 1.0, 0.0;  // F p with F = 3 (e0 e1^T - e1 e0^T)
  const RowVec<double> stated = -4 * z.row(0) - gamma * p.row(0) + beta * g * F_p;

  ContinuousModel(*field, {ModelKind::stated, MetricKind::poincare, gamma, beta}).rhs(z, p, dz, dp);
  EXPECT_LE((dz.row(0) - g * p.row(0)).norm(), 1e-15);
  EXPECT_LE((dp.row(0) - stated).norm(), 1e-14);

  ContinuousModel(*field, {ModelKind::hamiltonian, MetricKind::poincare, gamma, beta}).rhs(z, p, dz, dp);
  EXPECT_LE((dp.row(0) - stated - 0.5 * 0.75 * p.squaredNorm() * z.row(0)).norm(), 1e-14);

  const ContinuousModel flat(*field, {ModelKind::hamiltonian, MetricKind::flat, gamma, beta});
  flat.rhs(z, p, dz, dp);
  EXPECT_LE((dz - p).norm(), 0.0);
  EXPECT_LE((dp.row(0) - (-4 * z.row(0) - gamma * p.row(0) + beta * F_p)).norm(), 1e-14);
  EXPECT_NEAR(flat.energy(z, p)(0), 0.5 * 4 * 0.25 + 0.5 * p.squaredNorm(), 1e-15);

  // The flattened interface is the same function.
  const Vec<double> y = pack_state(z, p);
  Vec<double> dy(y.size());
  flat.rhs(y.data(), dy.data(), 1);
  EXPECT_EQ(dy.head(3).transpose(), dz.row(0));
  EXPECT_EQ(dy.tail(3).transpose(), dp.row(0));
}

// ---- accuracy against closed forms, conservation, dissipation -------------------------------

// Flat metric, harmonic field, no friction: z(t) = z0 cos(w t) + (p0 / w) sin(w t) exactly.
TEST(ReferenceSolvers, MatchTheHarmonicOscillatorsClosedForm) {
  const int D = 4;
  const double w = 1.7, t_end = 1.3;
  const auto field = fields::make_field<double>("harmonic:omega=1.7", D);
  const ContinuousModel model(*field, {ModelKind::hamiltonian, MetricKind::flat, 0.0, 1.0});
  Mat<double> z0, p0;
  initial_state(3, D, 0.2, 0.5, 0.6, 2u, z0, p0);
  const Mat<double> z_exact = z0 * std::cos(w * t_end) + p0 * (std::sin(w * t_end) / w);
  const Mat<double> p_exact = p0 * std::cos(w * t_end) - z0 * (w * std::sin(w * t_end));
  for (const std::string& name : solver_names()) {
    const Solution s = solve(model, name, z0, p0, t_end, kTol, kTol);
    EXPECT_LE(max_abs_diff(s.z, z_exact), expected_accuracy(name)) << name;
    EXPECT_LE(max_abs_diff(s.p, p_exact), expected_accuracy(name)) << name;
    EXPECT_GT(s.steps, 0) << name;
    EXPECT_GT(s.rhs_evals, s.steps) << name;
  }
}

double energy_drift(const ContinuousModel& model, const Solution& s, const Mat<double>& z0, const Mat<double>& p0) {
  const Vec<double> H0 = model.energy(z0, p0);
  double drift = 0;
  for (size_t k = 0; k < s.times.size(); ++k)
    drift = std::max(drift, (model.energy(s.z_at[k], s.p_at[k]) - H0).lpNorm<Eigen::Infinity>());
  return drift;
}

// gamma = 0: the hamiltonian model conserves H = Phi + 1/2 lambda^-2 |p|^2 over t = 2 on both
// metrics (with or without curl, which does no work); the stated model does not on the ball.
TEST(ReferenceSolvers, HamiltonianModelConservesEnergy) {
  const std::vector<double> times = {0.5, 1.0, 1.5, 2.0};
  for (const char* spec : {"harmonic", "hyperbolic-drive", "double-well", "harmonic+double-well:a=3",
                           "hyperbolic-drive+multiplane-curl:s=2"})
    for (int D : {3, 8})
      for (MetricKind metric : {MetricKind::poincare, MetricKind::flat}) {
        if (metric == MetricKind::flat && std::string(spec).find("hyperbolic") != std::string::npos)
          continue;  // it leaves the ball within t = 2 (see SolversAgree)
        SCOPED_TRACE(std::string(spec) + " D=" + std::to_string(D) + " " + to_string(metric));
        const auto field = fields::make_field<double>(spec, D);
        const ContinuousModel model(*field, {ModelKind::hamiltonian, metric, 0.0, 1.0});
        Mat<double> z0, p0;
        initial_state(2, D, 0.3, 0.6, 0.8, 40u + unsigned(D), z0, p0);
        for (const std::string& name : solver_names()) {
          const Solution s = solve(model, name, z0, p0, 2.0, kTol, kTol, times);
          const double drift = energy_drift(model, s, z0, p0);
          EXPECT_LE(drift, expected_accuracy(name)) << name;
        }
      }
}

TEST(ReferenceSolvers, StatedModelDoesNotConserveEnergyOnTheBall) {
  const int D = 3;
  const auto field = fields::make_field<double>("harmonic", D);
  Mat<double> z0, p0;
  initial_state(2, D, 0.3, 0.6, 0.8, 40u + unsigned(D), z0, p0);
  const ContinuousModel stated(*field, {ModelKind::stated, MetricKind::poincare, 0.0, 1.0});
  const Solution s = solve(stated, "odeint-rk78", z0, p0, 2.0, kTol, kTol, {0.5, 1.0, 1.5, 2.0});
  EXPECT_GT(energy_drift(stated, s, z0, p0), 1e-4);
}

// With friction, dH/dt = -gamma lambda^-2 |p|^2 < 0: H decreases at every output time.
TEST(ReferenceSolvers, FrictionDissipatesEnergy) {
  const int D = 8;
  const auto field = fields::make_field<double>("double-well+rank2-curl:s=2", D);
  const ContinuousModel model(*field, {ModelKind::hamiltonian, MetricKind::poincare, 0.5, 1.0});
  Mat<double> z0, p0;
  initial_state(2, D, 0.3, 0.6, 0.8, 3u, z0, p0);
  const Solution s = solve(model, "cvode-bdf", z0, p0, 2.0, kTol, kTol, {0.5, 1.0, 1.5, 2.0});
  Vec<double> previous = model.energy(z0, p0);
  for (size_t k = 0; k < s.times.size(); ++k) {
    const Vec<double> H = model.energy(s.z_at[k], s.p_at[k]);
    EXPECT_LT(H.maxCoeff() - 0, std::numeric_limits<double>::infinity());
    for (Index b = 0; b < H.size(); ++b) EXPECT_LT(H(b), previous(b) - 1e-6) << "t=" << s.times[k];
    previous = H;
  }
}

// ---- output times -----------------------------------------------------------------------------

TEST(ReferenceSolvers, OutputTimesAreExactStops) {
  const int D = 3;
  const auto field = fields::make_field<double>("hyperbolic-drive+rank2-curl", D);
  const ContinuousModel model(*field, {ModelKind::hamiltonian, MetricKind::poincare, 0.1, 1.0});
  Mat<double> z0, p0;
  initial_state(2, D, 0.3, 0.5, 0.7, 8u, z0, p0);
  for (const std::string& name : solver_names()) {
    SCOPED_TRACE(name);
    const Solution s = solve(model, name, z0, p0, 1.0, kTol, kTol, {0.0, 0.3, 0.3, 1.0});
    ASSERT_EQ(s.times.size(), 4u);
    ASSERT_EQ(s.z_at.size(), 4u);
    ASSERT_EQ(s.p_at.size(), 4u);
    EXPECT_EQ(s.z_at[0], z0);  // t = 0 is the initial state itself
    EXPECT_EQ(s.p_at[0], p0);
    EXPECT_EQ(s.z_at[1], s.z_at[2]);
    EXPECT_EQ(s.z_at[3], s.z);  // t_end listed among the outputs is the final state
    EXPECT_EQ(s.p_at[3], s.p);
    // Stopping at 0.3 is a stop, not an interpolation: a solve ending there gives the same state.
    const Solution to = solve(model, name, z0, p0, 0.3, kTol, kTol);
    EXPECT_LE(max_abs_diff(to.z, s.z_at[1]), 1e-15);
    EXPECT_LE(max_abs_diff(to.p, s.p_at[1]), 1e-15);
    // And the intermediate stop perturbs the final state by no more than the tolerance does.
    const Solution direct = solve(model, name, z0, p0, 1.0, kTol, kTol);
    EXPECT_LE(max_abs_diff(direct.z, s.z), 1e-10);
  }
}

// ---- errors -----------------------------------------------------------------------------------

TEST(ReferenceSolvers, BadInputThrowsInputError) {
  const auto field = fields::make_field<double>("harmonic", 3);
  const ContinuousModel model(*field, {});
  Mat<double> z0, p0;
  initial_state(2, 3, 0.3, 0.5, 0.5, 1u, z0, p0);
  try {
    solve(model, "rk4", z0, p0, 1.0, kTol, kTol);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown reference solver 'rk4'"));
    EXPECT_THAT(e.what(), HasSubstr("cvode-adams, cvode-bdf, arkode-erk, odeint-rk78, odeint-bs"));
  }
  EXPECT_THROW(solve(model, "cvode-bdf", Mat<double>::Zero(2, 4), Mat<double>::Zero(2, 4), 1.0, kTol, kTol),
               InputError);
  EXPECT_THROW(solve(model, "cvode-bdf", z0, Mat<double>::Zero(1, 3), 1.0, kTol, kTol), InputError);
  EXPECT_THROW(solve(model, "cvode-bdf", z0, p0, 0.0, kTol, kTol), InputError);
  EXPECT_THROW(solve(model, "cvode-bdf", z0, p0, 1.0, 0.0, kTol), InputError);
  EXPECT_THROW(solve(model, "cvode-bdf", z0, p0, 1.0, kTol, -1.0), InputError);
  EXPECT_THROW(solve(model, "cvode-bdf", z0, p0, 1.0, kTol, kTol, {0.5, 0.2}), InputError);
  EXPECT_THROW(solve(model, "cvode-bdf", z0, p0, 1.0, kTol, kTol, {1.5}), InputError);
  Mat<double> bad = z0;
  bad(0, 0) = std::nan("");
  EXPECT_THROW(solve(model, "cvode-bdf", bad, p0, 1.0, kTol, kTol), InputError);
}

// A field that fails in one of two ways once a particle passes x_0 = 0.35.
class FailingField final : public Field<double> {
 public:
  explicit FailingField(bool throws) : throws_(throws) {}
  int dim() const override { return 2; }
  void evaluate(const Mat<double>& z, FieldValues<double>& out) const override {
    out.force = Mat<double>::Zero(z.rows(), 2);
    out.control = Mat<double>::Zero(z.rows(), 2);
    out.phi = Mat<double>::Zero(z.rows(), 1);
    if (z.col(0).maxCoeff() > 0.35) {
      if (throws_) throw std::runtime_error("field exploded");
      out.force.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  bool has_curl() const override { return false; }
  void curl(const Mat<double>& z, Mat<double>& F) const override { F = Mat<double>::Zero(z.rows(), 4); }
  std::string name() const override { return "failing"; }

 private:
  bool throws_;
};

TEST(ReferenceSolvers, FailuresBecomeRuntimeErrors) {
  Mat<double> z0(1, 2), p0(1, 2);
  z0 << 0.3, 0.0;
  p0 << 1.0, 0.0;  // flat metric: x_0 passes 0.35 at t = 0.05
  for (bool throws : {true, false}) {
    const FailingField field(throws);
    const ContinuousModel model(field, {ModelKind::stated, MetricKind::flat, 0.0, 1.0});
    for (const std::string& name : solver_names()) {
      SCOPED_TRACE(name + (throws ? " throwing rhs" : " NaN rhs"));
      try {
        solve(model, name, z0, p0, 1.0, kTol, kTol);
        ADD_FAILURE() << "no error";
      } catch (const InputError& e) {
        ADD_FAILURE() << "InputError " << e.what();
      } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(), HasSubstr(name));
        EXPECT_THAT(e.what(), HasSubstr(throws ? "field exploded" : "right-hand side is not finite"));
      }
    }
  }
}

// ---- all five solvers agree -------------------------------------------------------------------

using AgreementCase = std::tuple<std::string, int, ModelKind, MetricKind>;

class SolversAgree : public ::testing::TestWithParam<AgreementCase> {};

TEST_P(SolversAgree, PairwiseToOneInABillion) {
  const auto& [spec, D, kind, metric] = GetParam();
  const auto field = fields::make_field<double>(spec, D);
  const ContinuousModel model(*field, {kind, metric, 0.2, 1.0});
  Mat<double> z0, p0;
  // Flat space has no metric to slow particles near the boundary. There the hyperbolic drive's
  // outward kick (at least 2 alpha = 1) ejects a particle from the ball before t = 1, into the
  // region where the field is clamped and no longer smooth; so in flat space particles start
  // closer in and slower, and with the drive the horizon is halved. Every trajectory is checked
  // to stay well inside the ball.
  const bool flat = metric == MetricKind::flat;
  initial_state(2, D, flat ? 0.2 : 0.35, flat ? 0.3 : 0.6, flat ? 0.3 : 0.8, 17u + unsigned(D), z0, p0);
  const double t_end = flat && spec.find("hyperbolic-drive") != std::string::npos ? 0.5 : 1.0;
  const std::vector<double> times = {0.25 * t_end, 0.5 * t_end, 0.75 * t_end};

  std::vector<Solution> sol;
  for (const std::string& name : solver_names()) {
    sol.push_back(solve(model, name, z0, p0, t_end, kTol, kTol, times));
    for (const Mat<double>& z : sol.back().z_at) EXPECT_LT(z.rowwise().norm().maxCoeff(), 0.9) << name;
    EXPECT_LT(sol.back().z.rowwise().norm().maxCoeff(), 0.9) << name;
  }
  const double moved = max_abs_diff(sol[0].z, z0) + max_abs_diff(sol[0].p, p0);
  EXPECT_GT(moved, 0.05);  // the comparison is not between resting states
  const auto names = solver_names();
  double worst = 0;
  for (size_t a = 0; a < sol.size(); ++a)
    for (size_t b = a + 1; b < sol.size(); ++b) {
      const double d = std::max(max_abs_diff(sol[a].z, sol[b].z), max_abs_diff(sol[a].p, sol[b].p));
      worst = std::max(worst, d);
      EXPECT_LE(d, 1e-9) << names[a] << " vs " << names[b];
    }
  RecordProperty("worst_pairwise", std::to_string(worst));
  std::printf("%-40s D=%d %-11s %-8s worst pairwise %.2e  |z|max %.3f\n", spec.c_str(), D,
              to_string(kind).c_str(), to_string(metric).c_str(), worst,
              sol[0].z.rowwise().norm().maxCoeff());
}

INSTANTIATE_TEST_SUITE_P(
    AnalyticFields, SolversAgree,
    ::testing::Combine(::testing::Values("harmonic", "hyperbolic-drive", "double-well", "rank2-curl:s=3",
                                         "multiplane-curl", "hyperbolic-drive+rank2-curl", "harmonic+multiplane-curl"),
                       ::testing::Values(3, 8), ::testing::Values(ModelKind::stated, ModelKind::hamiltonian),
                       ::testing::Values(MetricKind::poincare, MetricKind::flat)),
    [](const ::testing::TestParamInfo<AgreementCase>& info) {
      std::string n = std::get<0>(info.param) + "_D" + std::to_string(std::get<1>(info.param)) + "_" +
                      to_string(std::get<2>(info.param)) + "_" + to_string(std::get<3>(info.param));
      for (char& c : n)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return n;
    });

}  // namespace
}  // namespace cwm::reference
