// Analytic force fields (integrators/fields/analytic.hpp) and field specs (field_spec.hpp):
// force == grad Phi by central differences and by Jet derivatives, antisymmetric curls, sums
// that add, and the spec grammar with its errors.
#include "integrators/fields/analytic.hpp"
#include "integrators/fields/field_spec.hpp"

#include <ceres/jet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

namespace cwm::fields {
namespace {

using ::testing::HasSubstr;

// B points inside the ball, radii spread over [0.1, 0.85], directions random.
Mat<double> ball_points(Index B, int D, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01;
  Mat<double> z(B, D);
  for (Index b = 0; b < B; ++b) {
    for (int k = 0; k < D; ++k) z(b, k) = n01(rng);
    z.row(b) *= (0.1 + 0.75 * double(b) / double(std::max<Index>(B - 1, 1))) / z.row(b).norm();
  }
  return z;
}

FieldValues<double> eval(const Field<double>& f, const Mat<double>& z) {
  FieldValues<double> v;
  f.evaluate(z, v);
  return v;
}

// Central differences of phi, one coordinate at a time: error O(h^2) + O(eps / h).
Mat<double> numeric_gradient(const Field<double>& f, const Mat<double>& z, double h = 1e-5) {
  Mat<double> g(z.rows(), z.cols());
  for (Index k = 0; k < z.cols(); ++k) {
    Mat<double> zp = z, zm = z;
    zp.col(k).array() += h;
    zm.col(k).array() -= h;
    g.col(k) = (eval(f, zp).phi - eval(f, zm).phi) / (2 * h);
  }
  return g;
}

const std::vector<std::string> kAnalyticSpecs = {
    "harmonic",         "harmonic:omega=2.5",   "hyperbolic-drive",  "hyperbolic-drive:alpha=1.3",
    "double-well",      "double-well:a=2,b=0.3", "rank2-curl:s=3",    "multiplane-curl",
    "hyperbolic-drive+rank2-curl:s=3", "harmonic+multiplane-curl:s=2", "harmonic:omega=0.5+double-well"};

TEST(AnalyticFields, ForceIsCentralDifferenceGradientOfPhi) {
  for (int D : {3, 8})
    for (const std::string& spec : kAnalyticSpecs) {
      SCOPED_TRACE(spec + " D=" + std::to_string(D));
      const auto f = make_field<double>(spec, D);
      const Mat<double> z = ball_points(7, D, 11u + unsigned(D));
      const FieldValues<double> v = eval(*f, z);
      const Mat<double> g = numeric_gradient(*f, z);
      ASSERT_EQ(v.force.rows(), 7);
      ASSERT_EQ(v.force.cols(), D);
      for (Index b = 0; b < z.rows(); ++b) {
        const double scale = std::max(1.0, v.force.row(b).lpNorm<Eigen::Infinity>());
        EXPECT_LE((v.force.row(b) - g.row(b)).lpNorm<Eigen::Infinity>(), 1e-7 * scale) << "row " << b;
      }
      EXPECT_EQ(v.control.rows(), 7);
      EXPECT_EQ(v.control.cols(), D);
      EXPECT_EQ(v.control.lpNorm<Eigen::Infinity>(), 0.0);
      EXPECT_EQ(v.phi.rows(), 7);
      EXPECT_EQ(v.phi.cols(), 1);
    }
}

// The closed-form gradient against forward-mode derivatives of the closed-form potential:
// agreement to rounding, and proof that the fields compile for ceres::Jet.
TEST(AnalyticFields, GradientMatchesJetDerivativeOfPotential) {
  using J = ceres::Jet<double, 8>;
  constexpr int D = 8;
  const Mat<double> z = ball_points(5, D, 3u);
  Mat<J> zj(z.rows(), D);
  for (Index b = 0; b < z.rows(); ++b)
    for (int k = 0; k < D; ++k) zj(b, k) = J(z(b, k), k);
  const HarmonicField<J> h(D, 1.7);
  const HyperbolicDriveField<J> hd(D, 0.8);
  const DoubleWellField<J> dw(D, 1.5, 0.4);
  for (const AnalyticField<J>* f : std::vector<const AnalyticField<J>*>{&h, &hd, &dw}) {
    SCOPED_TRACE(f->name());
    const Mat<J> phi = f->potential(zj), grad = f->gradient(zj);
    for (Index b = 0; b < z.rows(); ++b)
      for (int k = 0; k < D; ++k) {
        const double exact = grad(b, k).a;
        EXPECT_NEAR(phi(b, 0).v(k), exact, 1e-12 * std::max(1.0, std::abs(exact)));
      }
  }
}

TEST(AnalyticFields, CompileAndAgreeInFloat) {
  const Mat<double> z = ball_points(4, 3, 5u);
  const auto fd = make_field<double>("hyperbolic-drive+harmonic+rank2-curl", 3);
  const auto ff = make_field<float>("hyperbolic-drive+harmonic+rank2-curl", 3);
  FieldValues<float> vf;
  ff->evaluate(cast<float>(z), vf);
  const FieldValues<double> vd = eval(*fd, z);
  EXPECT_LE((cast<double>(vf.force) - vd.force).lpNorm<Eigen::Infinity>(), 1e-5);
  EXPECT_LE((cast<double>(vf.phi) - vd.phi).lpNorm<Eigen::Infinity>(), 1e-5);
}

// evaluate_forces() gives evaluate()'s force and control bit for bit, for every spec.
TEST(AnalyticFields, EvaluateForcesIsEvaluateWithoutPhi) {
  const Mat<double> z = ball_points(9, 8, 12u);
  for (const std::string& spec : kAnalyticSpecs) {
    const auto f = make_field<double>(spec, 8);
    const FieldValues<double> full = eval(*f, z);
    FieldValues<double> forces;
    f->evaluate_forces(z, forces);
    EXPECT_EQ(forces.force, full.force) << spec;
    EXPECT_EQ(forces.control, full.control) << spec;
    EXPECT_EQ(forces.control.rows(), 9) << spec;
  }
}

// Specs work for every scalar type; a Jet field's values equal the double field's.
TEST(AnalyticFields, SpecsBuildJetFields) {
  using J = ceres::Jet<double, 3>;
  const Mat<double> z = ball_points(4, 3, 6u);
  const std::string spec = "hyperbolic-drive+double-well+multiplane-curl:s=2";
  const auto fj = make_field<J>(spec, 3);
  FieldValues<J> vj;
  fj->evaluate(cast<J>(z), vj);
  Mat<J> Fj;
  fj->curl(cast<J>(z), Fj);
  const FieldValues<double> vd = eval(*make_field<double>(spec, 3), z);
  for (Index b = 0; b < z.rows(); ++b) {
    EXPECT_EQ(vj.phi(b, 0).a, vd.phi(b, 0));
    for (int k = 0; k < 3; ++k) EXPECT_EQ(vj.force(b, k).a, vd.force(b, k));
  }
  EXPECT_EQ(Fj(0, 1).a, 2.0);
  EXPECT_EQ(fj->name(), "hyperbolic-drive:alpha=0.5+double-well:a=1,b=0.5+multiplane-curl:s=2,planes=1");
}

TEST(AnalyticFields, ClosedFormValues) {
  Mat<double> z(1, 3);
  z << 0.3, -0.4, 0.0;  // |z| = 0.5
  const FieldValues<double> h = eval(*make_field<double>("harmonic:omega=2", 3), z);
  EXPECT_DOUBLE_EQ(h.phi(0, 0), 0.5 * 4 * 0.25);
  EXPECT_DOUBLE_EQ(h.force(0, 1), 4 * -0.4);

  const FieldValues<double> hd = eval(*make_field<double>("hyperbolic-drive", 3), z);
  EXPECT_NEAR(hd.phi(0, 0), 0.5 * -2 * std::atanh(0.5), 1e-15);
  // |force| = 2 alpha / (1 - |z|^2) and it points along +z: the kick -force pushes outward.
  EXPECT_NEAR(hd.force.row(0).norm(), 2 * 0.5 / 0.75, 1e-14);
  EXPECT_LT(hd.force.row(0).dot(z.row(0)), 0.0);

  const FieldValues<double> dw = eval(*make_field<double>("double-well:a=2,b=0.5", 3), z);
  EXPECT_NEAR(dw.phi(0, 0), 2 * (0.09 - 0.25) * (0.09 - 0.25), 1e-15);
  EXPECT_NEAR(dw.force(0, 0), 8 * 0.3 * (0.09 - 0.25), 1e-15);
  EXPECT_EQ(dw.force(0, 1), 0.0);
}

// At the origin the drive's direction is undefined; the reference clamp keeps it finite (zero).
TEST(AnalyticFields, HyperbolicDriveIsFiniteAtOriginAndBoundary) {
  Mat<double> z = Mat<double>::Zero(2, 3);
  z(1, 0) = 1.0;
  const FieldValues<double> v = eval(*make_field<double>("hyperbolic-drive", 3), z);
  EXPECT_TRUE(v.force.allFinite());
  EXPECT_TRUE(v.phi.allFinite());
  EXPECT_EQ(v.force.row(0).norm(), 0.0);
  EXPECT_NEAR(v.phi(1, 0), -std::atanh(1 - 1e-6), 1e-9);
}

Mat<double> curl_of(const Field<double>& f, const Mat<double>& z) {
  Mat<double> F;
  f.curl(z, F);
  return F;
}

Mat<double> as_matrix(const Mat<double>& F, Index b, int D) {
  return Eigen::Map<const Mat<double>>(F.row(b).data(), D, D);
}

TEST(AnalyticFields, CurlsAreAntisymmetricWithTheStatedPlanes) {
  const int D = 8;
  const Mat<double> z = ball_points(3, D, 9u);
  for (const char* spec : {"rank2-curl:s=3,i=5,j=2", "multiplane-curl:s=1.2", "multiplane-curl:planes=4",
                                  "harmonic+rank2-curl+multiplane-curl"}) {
    SCOPED_TRACE(spec);
    const auto f = make_field<double>(spec, D);
    EXPECT_TRUE(f->has_curl());
    const Mat<double> F = curl_of(*f, z);
    ASSERT_EQ(F.rows(), 3);
    ASSERT_EQ(F.cols(), D * D);
    for (Index b = 0; b < 3; ++b) {
      const Mat<double> Fb = as_matrix(F, b, D);
      EXPECT_EQ((Fb + Fb.transpose()).lpNorm<Eigen::Infinity>(), 0.0);
      EXPECT_GT(Fb.lpNorm<Eigen::Infinity>(), 0.0);
    }
  }
  const Mat<double> r2 = as_matrix(curl_of(*make_field<double>("rank2-curl:s=3,i=5,j=2", D), z), 0, D);
  EXPECT_EQ(r2(5, 2), 3.0);
  EXPECT_EQ(r2(2, 5), -3.0);
  EXPECT_EQ(r2.cwiseAbs().sum(), 6.0);

  // multiplane-curl: planes (0,1), (2,3), (4,5) with s, s/2, s/3; default planes = min(3, D/2).
  const Mat<double> mp = as_matrix(curl_of(*make_field<double>("multiplane-curl:s=1.2", D), z), 1, D);
  EXPECT_DOUBLE_EQ(mp(0, 1), 1.2);
  EXPECT_DOUBLE_EQ(mp(2, 3), 0.6);
  EXPECT_DOUBLE_EQ(mp(4, 5), 0.4);
  EXPECT_DOUBLE_EQ(mp(5, 4), -0.4);
  EXPECT_EQ(mp(6, 7), 0.0);
  EXPECT_EQ(mp.cwiseAbs().sum(), 2 * (1.2 + 0.6 + 0.4));
  const Mat<double> mp3 = as_matrix(curl_of(*make_field<double>("multiplane-curl", 3), z.leftCols(3)), 0, 3);
  EXPECT_EQ(mp3.cwiseAbs().sum(), 2.0);  // D = 3: one plane

  for (const char* spec : {"harmonic", "hyperbolic-drive", "double-well+harmonic"}) {
    const auto f = make_field<double>(spec, D);
    EXPECT_FALSE(f->has_curl()) << spec;
    EXPECT_EQ(curl_of(*f, z).lpNorm<Eigen::Infinity>(), 0.0) << spec;
    EXPECT_EQ(curl_of(*f, z).cols(), D * D) << spec;
  }
}

TEST(AnalyticFields, SumsAddEveryPart) {
  const int D = 8;
  const Mat<double> z = ball_points(6, D, 21u);
  const std::vector<std::string> parts = {"hyperbolic-drive:alpha=0.7", "harmonic:omega=1.5", "rank2-curl:s=2",
                                          "multiplane-curl:s=0.5,planes=2"};
  const auto sum = make_field<double>(parts[0] + "+" + parts[1] + "+" + parts[2] + "+" + parts[3], D);
  EXPECT_EQ(sum->name(), "hyperbolic-drive:alpha=0.7+harmonic:omega=1.5+rank2-curl:s=2,i=0,j=1+"
                         "multiplane-curl:s=0.5,planes=2");
  EXPECT_EQ(sum->dim(), D);
  EXPECT_TRUE(sum->has_curl());
  FieldValues<double> expect{Mat<double>::Zero(6, D), Mat<double>::Zero(6, D), Mat<double>::Zero(6, 1)};
  Mat<double> expect_curl = Mat<double>::Zero(6, D * D);
  for (const std::string& p : parts) {
    const auto f = make_field<double>(p, D);
    const FieldValues<double> v = eval(*f, z);
    expect.force += v.force;
    expect.control += v.control;
    expect.phi += v.phi;
    expect_curl += curl_of(*f, z);
  }
  const FieldValues<double> got = eval(*sum, z);
  EXPECT_LE((got.force - expect.force).lpNorm<Eigen::Infinity>(), 1e-14);
  EXPECT_LE((got.phi - expect.phi).lpNorm<Eigen::Infinity>(), 1e-14);
  EXPECT_EQ(got.control.lpNorm<Eigen::Infinity>(), 0.0);
  EXPECT_LE((curl_of(*sum, z) - expect_curl).lpNorm<Eigen::Infinity>(), 1e-15);
  EXPECT_DOUBLE_EQ(as_matrix(curl_of(*sum, z), 0, D)(0, 1), 2.5);  // rank2 s=2 plus plane one s=0.5
}

TEST(FieldSpec, ParsesNamesParametersAndWhitespace) {
  const auto terms = parse_field_spec(" hyperbolic-drive + rank2-curl: s = 3 , j=2 ");
  ASSERT_EQ(terms.size(), 2u);
  EXPECT_EQ(terms[0].name, "hyperbolic-drive");
  EXPECT_TRUE(terms[0].params.empty());
  EXPECT_EQ(terms[1].name, "rank2-curl");
  ASSERT_EQ(terms[1].params.size(), 2u);
  EXPECT_EQ(terms[1].params[0], (std::pair<std::string, std::string>{"s", "3"}));
  EXPECT_EQ(terms[1].params[1], (std::pair<std::string, std::string>{"j", "2"}));

  // An exponent's '+' is part of the number, not a new summand.
  const auto f = make_field<double>("harmonic:omega=1e+1+double-well:a=+2", 3);
  EXPECT_EQ(f->name(), "harmonic:omega=10+double-well:a=2,b=0.5");
  EXPECT_EQ(make_field<double>("harmonic", 3)->name(), "harmonic:omega=1");
  EXPECT_EQ(make_field<double>("rank2-curl:i=2,j=0,s=-1.5", 3)->name(), "rank2-curl:s=-1.5,i=2,j=0");

  Mat<double> z(1, 3);
  z << 0.1, 0.2, 0.3;
  EXPECT_DOUBLE_EQ(eval(*make_field<double>("harmonic:omega=2", 3), z).force(0, 2), 4 * 0.3);
}

void expect_input_error(const std::string& spec, int D, const std::string& fragment) {
  try {
    make_field<double>(spec, D);
    ADD_FAILURE() << "no error for '" << spec << "'";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(fragment)) << spec;
  }
}

TEST(FieldSpec, ErrorsNameTheFault) {
  expect_input_error("harmonc", 3, "unknown field 'harmonc'");
  expect_input_error("harmonc", 3, "known: double-well, harmonic");
  expect_input_error("harmonic:omgea=2", 3, "unknown parameter 'omgea'");
  expect_input_error("harmonic:omgea=2", 3, "takes: omega");
  expect_input_error("harmonic:omega=fast", 3, "omega='fast' is not a finite number");
  expect_input_error("harmonic:omega=2x", 3, "omega='2x'");
  expect_input_error("harmonic:omega=inf", 3, "not a finite number");
  expect_input_error("multiplane-curl:planes=1.5", 8, "planes='1.5' is not an integer");
  expect_input_error("multiplane-curl:planes=5", 8, "planes=5 needs 1 <= planes <= D/2 = 4");
  expect_input_error("multiplane-curl", 1, "planes=0");
  expect_input_error("rank2-curl:i=1,j=1", 3, "plane (1,1)");
  expect_input_error("rank2-curl:j=3", 3, "plane (0,3)");
  expect_input_error("", 3, "empty");
  expect_input_error("harmonic+", 3, "empty summand");
  expect_input_error("harmonic:", 3, "no parameters");
  expect_input_error("harmonic:omega", 3, "'omega' of 'harmonic' has no '='");
  expect_input_error("harmonic:=2", 3, "empty name");
  expect_input_error("harmonic:omega=", 3, "'omega' of 'harmonic' has an empty value");
  expect_input_error("harmonic:omega=1,omega=2", 3, "given twice");
  expect_input_error(":omega=1", 3, "no field name");
  expect_input_error("harmonic", 0, "dimension must be >= 1");
}

TEST(FieldSpec, WrongPointDimensionThrows) {
  const auto f = make_field<double>("harmonic+rank2-curl", 3);
  FieldValues<double> v;
  EXPECT_THROW(f->evaluate(Mat<double>::Zero(2, 4), v), InputError);
}

// The hook the learned field uses: a factory registered under a new name is accepted by
// make_field, inside sums, with its own parameters checked like the built-in ones.
class ScaledHarmonic final : public Field<double> {
 public:
  ScaledHarmonic(int d, double k) : d_(d), k_(k) {}
  int dim() const override { return d_; }
  void evaluate(const Mat<double>& z, FieldValues<double>& out) const override {
    out.force = k_ * z;
    out.control = Mat<double>::Constant(z.rows(), d_, 1.0);
    out.phi = 0.5 * k_ * z.rowwise().squaredNorm();
  }
  bool has_curl() const override { return false; }
  void curl(const Mat<double>& z, Mat<double>& F) const override { F = Mat<double>::Zero(z.rows(), d_ * d_); }
  std::string name() const override { return "test-scaled:k=" + format_param(k_); }

 private:
  int d_;
  double k_;
};

TEST(FieldSpec, RegisteredFactoriesJoinTheGrammar) {
  register_field<double>("test-scaled", [](FieldParams& p, int d) -> std::unique_ptr<Field<double>> {
    return std::make_unique<ScaledHarmonic>(d, p.number("k", 1.0));
  });
  EXPECT_THROW(register_field<double>("test-scaled", nullptr), std::logic_error);
  EXPECT_THROW(register_field<double>("1bad", nullptr), std::logic_error);
  const auto names = field_names<double>();
  EXPECT_NE(std::find(names.begin(), names.end(), "test-scaled"), names.end());
  // Registration is per scalar type: float does not know the new name.
  EXPECT_THROW(make_field<float>("test-scaled", 3), InputError);

  Mat<double> z(1, 3);
  z << 0.1, 0.2, 0.3;
  const auto f = make_field<double>("harmonic:omega=2+test-scaled:k=3", 3);
  const FieldValues<double> v = eval(*f, z);
  EXPECT_DOUBLE_EQ(v.force(0, 1), 4 * 0.2 + 3 * 0.2);
  EXPECT_DOUBLE_EQ(v.control(0, 1), 1.0);  // controls add too
  EXPECT_THROW(make_field<double>("test-scaled:q=1", 3), InputError);
}

}  // namespace
}  // namespace cwm::fields
