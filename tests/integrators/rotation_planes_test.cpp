// A curl in plane form (Field::curl_planes()): which fields offer it, and that the rotation
// sub-step on the planes is the matrix rotation to rounding, for every variant and in a stepper.
#include <gtest/gtest.h>

#include <random>

#include "integrators/fields/analytic.hpp"
#include "integrators/fields/field_spec.hpp"
#include "integrators/schemes/presets.hpp"
#include "integrators/schemes/stepper.hpp"
#include "integrators/substeps/variant_names.hpp"

namespace cwm {
namespace {

// Points of radius up to 0.9 and momenta of size ~1, from a seeded engine.
void random_state(Index B, Index D, std::uint64_t seed, Mat<double>& z, Mat<double>& p) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> u(0.0, 0.9);
  z.resize(B, D), p.resize(B, D);
  for (Index k = 0; k < z.size(); ++k) z.data()[k] = n01(rng), p.data()[k] = n01(rng);
  for (Index b = 0; b < B; ++b) z.row(b) *= u(rng) / z.row(b).norm();
}

// The same field with its plane form hidden: the stepper then takes the matrix path.
class MatrixOnly final : public ForwardingField<double> {
 public:
  using ForwardingField<double>::ForwardingField;
  const std::vector<CurlPlane>* curl_planes() const override { return nullptr; }
};

TEST(CurlPlanes, AreOfferedForDisjointConstantPlanesOnly) {
  EXPECT_NE(fields::make_rank2_curl<double>(8, 1.0, 2, 5)->curl_planes(), nullptr);
  EXPECT_EQ(fields::make_multiplane_curl<double>(8, 1.0, 4)->curl_planes()->size(), 4u);
  // Two planes sharing axis 1 do not commute: only the matrix describes their sum.
  fields::ConstantCurlField<double> overlapping(4, {{0, 1, 1.0}, {1, 2, 0.5}}, "overlap");
  EXPECT_EQ(overlapping.curl_planes(), nullptr);
  EXPECT_EQ(fields::make_field<double>("harmonic", 4)->curl_planes(), nullptr);
  // Sums: planar when every curl term is and the union is disjoint.
  const auto sum = fields::make_field<double>("hyperbolic-drive+rank2-curl", 16);
  ASSERT_NE(sum->curl_planes(), nullptr);
  EXPECT_EQ(sum->curl_planes()->size(), 1u);
  EXPECT_EQ(fields::make_field<double>("rank2-curl:i=0,j=1+rank2-curl:i=1,j=2", 4)->curl_planes(), nullptr);
  EXPECT_EQ(fields::make_field<double>("rank2-curl:i=0,j=1+rank2-curl:i=2,j=3", 4)->curl_planes()->size(), 2u);
  // And the planes sum to the matrix the field's curl() gives.
  const auto multi = fields::make_field<double>("multiplane-curl:s=3,planes=3+rank2-curl:i=7,j=9", 12);
  Mat<double> F;
  multi->curl(Mat<double>::Zero(1, 12), F);
  Mat<double> from_planes = Mat<double>::Zero(12, 12);
  for (const CurlPlane& pl : *multi->curl_planes()) from_planes(pl.i, pl.j) += pl.strength, from_planes(pl.j, pl.i) -= pl.strength;
  EXPECT_EQ(Mat<double>(Eigen::Map<const Mat<double>>(F.data(), 12, 12)), from_planes);
}

struct Case {
  const char* field;
  double beta;
};

TEST(CurlPlanes, RotateAsTheMatrixDoesForEveryVariant) {
  // Strong and weak couplings (|T| up to ~40 at the ball's edge), one and several planes.
  for (const Case c : {Case{"rank2-curl:s=2,i=3,j=11", 0.3}, Case{"multiplane-curl:s=5,planes=6", 4.0},
                       Case{"hyperbolic-drive+multiplane-curl+rank2-curl:i=14,j=15", 1.0}}) {
    const auto field = fields::make_field<double>(c.field, 16);
    Mat<double> z, p0;
    random_state(64, 16, 9, z, p0);
    Mat<double> F;
    field->curl(z, F);
    for (const auto& [name, v, doc] : rotation_variants()) {
      for (const Geometry g : {Geometry{Metric::Poincare, MetricFactors::Exact}, Geometry{Metric::Flat, MetricFactors::Exact}}) {
        Mat<double> p_matrix = p0, p_planes = p0;
        rotate(p_matrix, z, F, 0.05, c.beta, v, g);
        rotate_planes(p_planes, z, *field->curl_planes(), 0.05, c.beta, v, g);
        for (Index b = 0; b < z.rows(); ++b)
          EXPECT_LE((p_planes.row(b) - p_matrix.row(b)).norm(), 1e-14 * p_matrix.row(b).norm())
              << c.field << " " << name << " row " << b;
      }
    }
  }
}

TEST(CurlPlanes, CayleyOnPlanesKeepsTheNorm) {
  const auto field = fields::make_field<double>("multiplane-curl:s=50,planes=8", 16);
  Mat<double> z, p;
  random_state(256, 16, 3, z, p);
  const Vec<double> before = geom::norms(p);
  for (int k = 0; k < 100; ++k)
    rotate_planes(p, z, *field->curl_planes(), 0.1, 1.0, RotationVariant::Cayley, Geometry{Metric::Poincare, MetricFactors::Exact});
  const Vec<double> after = geom::norms(p);
  for (Index b = 0; b < p.rows(); ++b) EXPECT_NEAR(after(b), before(b), 1e-13 * before(b)) << b;
}

TEST(CurlPlanes, TheStepperTakesThePlanePathAndAgreesWithTheMatrixPath) {
  // 200 thermostatted steps of every preset: the plane path and the matrix path stay within
  // 1e-12 of each other (roundings of order 1e-16 per step, carried by a contracting flow).
  const auto field = fields::make_field<double>("hyperbolic-drive+rank2-curl:s=3", 16);
  const MatrixOnly matrix(*field);
  for (const SchemePreset& preset : scheme_presets()) {
    StepParams par;
    apply_variants(par, preset.variants);
    par.h = 0.01, par.T_c = 0.1, par.beta_curl = 1.0;
    Mat<double> z, p;
    random_state(16, 16, 5, z, p);
    Mat<double> zm = z, pm = p;
    Stepper<double> planes(preset.scheme(), par), dense(preset.scheme(), par);
    PhiloxNoise<double> n1(8), n2(8);
    for (int k = 0; k < 200; ++k) planes.advance(z, p, *field, n1), dense.advance(zm, pm, matrix, n2);
    EXPECT_LE((z - zm).cwiseAbs().maxCoeff(), 1e-12) << preset.name;
    EXPECT_LE((p - pm).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, pm.cwiseAbs().maxCoeff())) << preset.name;
    EXPECT_EQ(planes.curl_evaluations(), dense.curl_evaluations()) << preset.name;
  }
}

}  // namespace
}  // namespace cwm
