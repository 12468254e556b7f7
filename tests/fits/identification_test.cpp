// Parameter identification (integrators/fits/identification.hpp): the parametrised Jet rollout is
// the library's integrator (it reproduces the data to rounding, its derivatives are central
// differences), noise-free data give the true gamma, alpha, beta_curl and kick weight to 1e-6,
// noisy data give errors of the size of the reported standard errors, and parameters the data
// cannot separate are reported as not identifiable.
#include <ceres/jet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "integrators/fits/identification.hpp"
#include "integrators/fits/identification_model.hpp"

namespace cwm::fits {
namespace {

using ::testing::HasSubstr;

PhysicalParams truth() {
  PhysicalParams p;
  p[ParamId::Gamma] = 0.8;
  p[ParamId::Alpha] = 0.35;
  p[ParamId::BetaCurl] = 1.3;
  return p;
}

TEST(IdentificationModel, ReproducesTheLibraryIntegratorAtTheTrueParameters) {
  for (const char* scheme : {"seed", "BAOAB", "OBABO", "B/2 A/2 O A/2 B/2 R"}) {
    SCOPED_TRACE(scheme);
    TrajectorySetup s;
    s.scheme = scheme;
    const Trajectories t = simulate_trajectories(s, truth(), 0.0);
    const IdentificationScheme sch = make_identification_scheme(scheme, s.dt);
    const auto known = make_known_field<double>(s.field, s.dim);
    const double theta[4] = {t.truth[ParamId::Gamma], t.truth[ParamId::Alpha], t.truth[ParamId::BetaCurl],
                             t.truth[ParamId::KickWeight]};
    const auto z = rollout_positions<double>(sch, known.get(), s.dim, theta, t.z0, t.p0, s.steps);
    double worst = 0, moved = 0;
    for (size_t n = 0; n < z.size(); ++n) {
      worst = std::max(worst, (z[n] - t.z_clean[n]).cwiseAbs().maxCoeff());
      moved = std::max(moved, (t.z_clean[n] - t.z0).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-13);
    EXPECT_GT(moved, 0.05);  // the trajectories go somewhere
    EXPECT_EQ(t.z, t.z_clean);
  }
}

TEST(IdentificationModel, JetDerivativesAreCentralDifferences) {
  TrajectorySetup s;
  s.steps = 10;
  const Trajectories t = simulate_trajectories(s, truth(), 0.0);
  const IdentificationScheme sch = make_identification_scheme("seed", s.dt);
  using J = ceres::Jet<double, 4>;
  const auto kd = make_known_field<double>(s.field, s.dim);
  const auto kj = make_known_field<J>(s.field, s.dim);
  const double th[4] = {0.8, 0.35, 1.3, 1.5};
  J thj[4];
  for (int k = 0; k < 4; ++k) thj[k] = J(th[k], k);
  const auto zj = rollout_positions<J>(sch, kj.get(), s.dim, thj, t.z0, t.p0, s.steps);
  for (int k = 0; k < 4; ++k) {
    double tp[4], tm[4];
    std::copy(th, th + 4, tp), std::copy(th, th + 4, tm);
    const double eps = 1e-6;
    tp[k] += eps, tm[k] -= eps;
    const auto zp = rollout_positions<double>(sch, kd.get(), s.dim, tp, t.z0, t.p0, s.steps);
    const auto zm = rollout_positions<double>(sch, kd.get(), s.dim, tm, t.z0, t.p0, s.steps);
    const Mat<double> fd = (zp.back() - zm.back()) / (2 * eps);
    for (Index i = 0; i < fd.size(); ++i) EXPECT_NEAR(zj.back().data()[i].v[k], fd.data()[i], 1e-7) << "param " << k;
  }
}

TEST(Identification, NoiseFreeRecoveryOfAllFourParametersOfTheSeedScheme) {
  const Trajectories t = simulate_trajectories(TrajectorySetup{}, truth(), 0.0);
  ASSERT_DOUBLE_EQ(t.truth[ParamId::KickWeight], 1.5);  // the seed step's 1.5 h of kick
  IdentifyOptions o;
  o.fit = parse_param_list("gamma,alpha,beta_curl,kick_weight");
  const IdentifyResult r = identify(t, o);
  EXPECT_TRUE(r.identifiable);
  for (ParamId id : kAllParams) {
    EXPECT_NEAR(r.estimate[id], t.truth[id], 1e-6) << param_name(id);
    EXPECT_GT(std::abs(r.start[id] - t.truth[id]), 0.1) << param_name(id);  // started well away
  }
  EXPECT_LT(r.rms_position_error, 1e-10);
}

TEST(Identification, NoiseFreeRecoveryWithAnotherScheme) {
  TrajectorySetup s;
  s.scheme = "BAOAB";
  const Trajectories t = simulate_trajectories(s, truth(), 0.0);
  const IdentifyResult r = identify(t, IdentifyOptions{});  // gamma, alpha, beta_curl
  for (ParamId id : {ParamId::Gamma, ParamId::Alpha, ParamId::BetaCurl})
    EXPECT_NEAR(r.estimate[id], t.truth[id], 1e-6) << param_name(id);
  EXPECT_EQ(r.estimate[ParamId::KickWeight], 1.0);  // held at the scheme as written
}

TEST(Identification, NoisyDataGiveErrorsOfTheSizeOfTheStandardErrors) {
  const Trajectories clean = simulate_trajectories(TrajectorySetup{}, truth(), 0.0);
  IdentifyOptions o;
  o.fit = parse_param_list("gamma,alpha,beta_curl,kick_weight");
  for (double sigma : {1e-4, 1e-3}) {
    const IdentifyResult r = identify(with_noise(clean, sigma, 17), o);
    EXPECT_NEAR(r.rms_position_error, sigma, 0.1 * sigma);  // the fit leaves the noise
    for (ParamId id : kAllParams) {
      const double se = r.std_error[size_t(id)];
      EXPECT_GT(se, 0) << param_name(id);
      EXPECT_LT(std::abs(r.estimate[id] - clean.truth[id]), 5 * se) << param_name(id) << " sigma " << sigma;
    }
  }
}

TEST(Identification, AlphaAndKickWeightNeedAKnownForce) {
  TrajectorySetup s;
  s.field = "rank2-curl:s=2";  // no known force: only kick_weight * alpha is visible
  s.steps = 15;
  const Trajectories t = simulate_trajectories(s, truth(), 0.0);
  IdentifyOptions o;
  o.fit = parse_param_list("alpha,kick_weight");
  EXPECT_FALSE(identify(t, o).identifiable);
}

TEST(Identification, FileRoundTripAndErrors) {
  TrajectorySetup s;
  s.steps = 5;
  const Trajectories t = simulate_trajectories(s, truth(), 1e-3);
  const io::File f = trajectories_file(t);
  const Trajectories back = read_trajectories(io::parse(io::serialize(f), "mem"), "mem");
  EXPECT_EQ(back.z.size(), 5u);
  EXPECT_EQ(back.z[4], t.z[4]);
  EXPECT_EQ(back.z0, t.z0);
  EXPECT_EQ(back.setup.scheme, "seed");
  EXPECT_EQ(back.noise_sigma, 1e-3);
  for (ParamId id : kAllParams) EXPECT_EQ(back.truth[id], t.truth[id]);
  io::File bad = f;
  bad.metadata.erase("format");
  EXPECT_THAT([&] { read_trajectories(bad, "x.safetensors"); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("not a trajectory file")));
  bad = f;
  bad.tensors["z"] = io::from_matrix(Mat<double>::Zero(1, 3), {1, 3});
  EXPECT_THROW(read_trajectories(bad, "x"), InputError);
  EXPECT_THROW(parse_param_list("gamma,gamma"), InputError);
  EXPECT_THROW(parse_param_list("mass"), InputError);
  PhysicalParams p;
  EXPECT_THROW(assign_params(p, "gamma=abc"), InputError);
  assign_params(p, "alpha=0.25,kick_weight=2");
  EXPECT_EQ(p[ParamId::Alpha], 0.25);
  EXPECT_EQ(p[ParamId::KickWeight], 2.0);
  EXPECT_THROW(make_identification_scheme("A/2 O A/2", 0.1), InputError);  // nothing to kick
}

}  // namespace
}  // namespace cwm::fits
