// Observers inside the step (integrators/schemes/step_observer.hpp) and the step loop
// (integrators/schemes/integrate.hpp): an observer sees every sub-step in order with its letter, weight
// and tau, measuring changes nothing (not a bit, not an evaluation), and integrate() is n steps.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "integrators/fields/field_spec.hpp"
#include "integrators/schemes/integrate.hpp"
#include "integrators/schemes/presets.hpp"

namespace cwm {
namespace {

struct Seen {
  char letter;
  double weight, tau;
  bool after;
};

struct Recorder {
  std::vector<Seen> seen;
  long kick_values_checked = 0;
  void before(const SubStepEvent<double>& e) { seen.push_back({e.letter(), e.weight(), e.tau, false}); }
  void after(const SubStepEvent<double>& e) {
    seen.push_back({e.letter(), e.weight(), e.tau, true});
    if (e.letter() == 'B') {
      // The kick's evaluation is cached: asking for it is free, and its net kick is force - control.
      const FieldValues<double>& v = e.values();
      EXPECT_LE((e.net_kick() - (v.force - v.control)).cwiseAbs().maxCoeff(), 0.0);
      ++kick_values_checked;
    }
  }
};

StepParams params() {
  StepParams par;
  par.h = 0.05, par.T_c = 0.1, par.beta_curl = 1.0;
  return par;
}

void start(Mat<double>& z, Mat<double>& p) {
  z = Mat<double>::Constant(3, 4, 0.2), p = Mat<double>::Constant(3, 4, 0.5);
  z(1, 2) = -0.3, p(2, 0) = -0.4;
}

TEST(StepObserver, SeesEverySubStepInOrderAndChangesNothing) {
  const auto field = fields::make_field<double>("hyperbolic-drive+rank2-curl:s=2", 4);
  for (const SchemePreset& preset : scheme_presets()) {
    const Scheme scheme = preset.scheme();
    Stepper<double> plain(scheme, params()), observed(scheme, params());
    PhiloxNoise<double> n1(3), n2(3);
    Mat<double> z1, p1, z2, p2;
    start(z1, p1), start(z2, p2);
    Recorder rec;
    for (int k = 0; k < 4; ++k) {
      plain.step(z1, p1, *field, n1);
      observed.step(z2, p2, *field, n2, rec);
    }
    EXPECT_TRUE(z1 == z2 && p1 == p2) << preset.name << ": observing changed the state";
    EXPECT_EQ(plain.force_evaluations(), observed.force_evaluations()) << preset.name;
    EXPECT_EQ(plain.curl_evaluations(), observed.curl_evaluations()) << preset.name;
    ASSERT_EQ(rec.seen.size(), 4 * 2 * scheme.steps.size()) << preset.name;
    for (size_t i = 0; i < rec.seen.size(); ++i) {
      const SubStep& s = scheme.steps[(i / 2) % scheme.steps.size()];
      EXPECT_EQ(rec.seen[i].letter, s.op);
      EXPECT_EQ(rec.seen[i].weight, s.fraction);
      EXPECT_EQ(rec.seen[i].tau, s.fraction * params().h);
      EXPECT_EQ(rec.seen[i].after, i % 2 == 1);
    }
    EXPECT_GT(rec.kick_values_checked, 0) << preset.name;
  }
}

TEST(StepObserver, RotationEventsShowTheCurlTheyUsed) {
  const auto field = fields::make_field<double>("harmonic+rank2-curl:s=3", 4);  // plane form
  Stepper<double> s(find_preset("BAOAB")->scheme(), params());
  PhiloxNoise<double> noise(1);
  Mat<double> z, p;
  start(z, p);
  int rotations = 0;
  struct {
    int& n;
    void after(const SubStepEvent<double>& e) {
      if (e.letter() != 'R') return;
      EXPECT_TRUE(e.rotated());
      ASSERT_NE(e.planes(), nullptr);
      EXPECT_EQ(e.planes()->size(), 1u);
      ++n;
    }
  } on_rotation{rotations};
  s.step(z, p, *field, noise, on_rotation);
  EXPECT_EQ(rotations, 2);  // BAOAB: R/2 twice
}

TEST(Integrate, IsNStepsAndGivesEachStepToTheObserver) {
  const auto field = fields::make_field<double>("double-well+multiplane-curl", 4);
  for (const Phi phi : {Phi::Evaluate, Phi::Skip}) {
    Stepper<double> by_hand(find_preset("ABOBA")->scheme(), params()), looped(find_preset("ABOBA")->scheme(), params());
    PhiloxNoise<double> n1(5), n2(5);
    Mat<double> z1, p1, z2, p2;
    start(z1, p1), start(z2, p2);
    std::vector<Mat<double>> phis;
    for (int k = 0; k < 7; ++k) phis.push_back(by_hand.step(z1, p1, *field, n1));
    std::vector<long> steps;
    integrate(looped, z2, p2, *field, n2, 7, [&](const StepState<double>& s) {
      steps.push_back(s.step);
      if (phi == Phi::Evaluate) {
        EXPECT_TRUE(s.phi() == phis[size_t(s.step - 1)]) << s.step;
      }
    }, phi);
    EXPECT_TRUE(z1 == z2 && p1 == p2);
    EXPECT_EQ(steps, (std::vector<long>{1, 2, 3, 4, 5, 6, 7}));
  }
}

TEST(Letters, EveryLetterHasAForwardAndAHarmonicMap) {
  for (const LetterSpec& l : kLetters) {
    EXPECT_NE(harmonic_map(l.symbol), nullptr) << l.symbol;
    EXPECT_NO_THROW(parse_scheme(std::string(1, l.symbol))) << l.symbol;
    EXPECT_EQ(letter_totals(parse_scheme(std::string(1, l.symbol) + "/2")).of(l.symbol), 0.5);
  }
  EXPECT_EQ(harmonic_map('X'), nullptr);
  EXPECT_THROW(Stepper<double>(Scheme{"x", {{'X', 1.0}}}, StepParams{}), std::invalid_argument);
  // The harmonic maps: A moves x by tau p, B moves p by -tau omega^2 x, O scales p by c1.
  const HarmonicOscillator o{2.0, 1.0, 1.0};
  Eigen::Matrix2d L = Eigen::Matrix2d::Identity(), W = Eigen::Matrix2d::Zero();
  harmonic_map('B')(0.1, o, L, W);
  EXPECT_DOUBLE_EQ(L(1, 0), -0.1 * 4.0);
  L.setIdentity();
  harmonic_map('O')(0.1, o, L, W);
  EXPECT_DOUBLE_EQ(L(1, 1), ou_coefficients(1.0, 0.1, 1.0).c1);
  EXPECT_GT(W(1, 1), 0.0);
}

}  // namespace
}  // namespace cwm
