// The numerics are templated on the scalar: float and ceres::Jet instantiate the geometry and a
// full BAOAB step of the world model, and agree with double (float to its precision; a Jet's
// value part exactly, its derivative part with central finite differences).
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "model/rollout.hpp"
#include "support/golden.hpp"

namespace cwm::test {
namespace {

using Jet = ceres::Jet<double, 3>;

template <class T>
Mat<T> step_once(const WorldModel<T>& m, Mat<T> z, Mat<T> p, const Mat<T>& a, const Mat<T>& rw, const Mat<T>& xi) {
  std::vector<double> v(xi.size());
  for (Index i = 0; i < xi.size(); ++i) v[i] = value_of(xi.data()[i]);
  TensorNoise<T> noise(v, z.rows(), z.cols());
  Stepper<T> s(seed_scheme(), reference_step_params(m));
  WorldModelField<T> f(m);
  f.set_context(rw, a);
  s.step(z, p, f, noise);
  Mat<T> out(z.rows(), 2 * z.cols());
  out << z, p;
  return out;
}

TEST(ScalarTypes, FloatStepMatchesDouble) {
  const Golden g("tiny");
  const auto md = g.model();
  const WorldModel<float> mf(g.config, cast_params<float>(md.params(), g.config));
  const Mat<double> z = g.get("probe.z"), p = g.get("probe.p"), a = g.get("probe.action"), rw = g.get("probe.rw"),
                    xi = g.get("probe.step.noise");
  const Mat<double> ref = step_once(md, z, p, a, rw, xi);
  const Mat<float> got = step_once(mf, cast<float>(z), cast<float>(p), cast<float>(a), cast<float>(rw), cast<float>(xi));
  EXPECT_LT((cast<double>(got) - ref).cwiseAbs().maxCoeff(), 2e-4 * std::max(1.0, ref.cwiseAbs().maxCoeff()));
}

TEST(ScalarTypes, JetGeometryAndStepCarryDerivatives) {
  const Golden g("tiny");
  const auto md = g.model();
  const WorldModel<Jet> mj(g.config, cast_params<Jet>(md.params(), g.config));
  const Mat<double> z = g.get("probe.z"), p = g.get("probe.p"), a = g.get("probe.action"), rw = g.get("probe.rw"),
                    xi = g.get("probe.step.noise");
  // Seed the derivative of z0's three coordinates of sample 0.
  Mat<Jet> zj = cast<Jet>(z);
  for (int i = 0; i < 3; ++i) zj(0, i).v[i] = 1.0;
  const Mat<Jet> dist = geom::distance(zj, cast<Jet>(Mat<double>(p * 0.1)));
  EXPECT_NEAR(dist(0, 0).a, geom::distance(z, Mat<double>(p * 0.1))(0), 1e-14);

  const Mat<Jet> out = step_once(mj, zj, cast<Jet>(p), cast<Jet>(a), cast<Jet>(rw), cast<Jet>(xi));
  const Mat<double> base = step_once(md, z, p, a, rw, xi);
  for (Index i = 0; i < out.size(); ++i) EXPECT_NEAR(out.data()[i].a, base.data()[i], 1e-13);
  const double eps = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Mat<double> zp = z, zm = z;
    zp(0, k) += eps, zm(0, k) -= eps;
    const Mat<double> fd = (step_once(md, zp, p, a, rw, xi) - step_once(md, zm, p, a, rw, xi)) / (2 * eps);
    for (Index c = 0; c < out.cols(); ++c)
      EXPECT_NEAR(out(0, c).v[k], fd(0, c), 1e-6 * std::max(1.0, std::abs(fd(0, c)))) << "d out[" << c << "] / d z" << k;
  }
}

// A Jet's atanh has std::atanh's value bit for bit (the double path's function), and the
// derivative 1 / (1 - x^2), on arguments spread over (-1, 1).
TEST(ScalarTypes, JetAtanhHasTheDoubleValueAndExactDerivative) {
  int checked = 0;
  for (int i = -999; i <= 999; i += 7) {
    const double x = i / 1000.0 + 1.0 / 3000.0;
    Jet j(x);
    j.v << 1.0, 0.0, -2.5;
    const Jet r = atanh_(j);
    EXPECT_EQ(r.a, std::atanh(x)) << x;
    EXPECT_NEAR(r.v(0), 1.0 / (1.0 - x * x), 1e-15 * (1.0 / (1.0 - x * x))) << x;
    EXPECT_EQ(r.v(1), 0.0);
    EXPECT_NEAR(r.v(2), -2.5 / (1.0 - x * x), 1e-15 * (2.5 / (1.0 - x * x))) << x;
    ++checked;
  }
  EXPECT_EQ(checked, 286);
}

}  // namespace
}  // namespace cwm::test
