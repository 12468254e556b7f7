// The curl instruments: what the model's R sub-step does to the momentum in a Phase-2 rollout
// (issue 14). The R sub-step turns p by the antisymmetric generator T = (tau/2) beta lambda^-2 F
// (integrators/substeps/rotation.hpp); the data's teacher has |T| of order 1e-3, and a trained
// curl far above 1 has no continuous-time meaning, so what the discrete map does there (turn,
// reflect, shrink |p|) is measured rather than assumed. A CurlObserver sees every R sub-step of a
// rollout and records, per sample:
//   T         ||T||_F of the generator the rotation used (before boris-tan's tan t / t rescaling)
//   angle     the angle between p- and p+ (acos of the clamped cosine), radians
//   ratio     |p+| / |p-|: 1 for the norm-preserving variants, < 1 where the reference's factor
//             2 / (1 + sum T^2) shrinks p
//   friction  -ln(ratio) / tau: the decay rate of |p| the rotation causes, comparable with gamma
//   reflect   p+ . p- < 0: the map turned p by more than a right angle
// A sample whose |p-| or |p+| is 0 has no direction: angle 0, ratio 1, friction 0.
// CurlInstruments summarises the records by quantiles over every sample x step x R sub-step
// (train/quantile.hpp). Observing changes nothing: the observer only reads the state.
#pragma once
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "core/scalar.hpp"
#include "random/noise.hpp"
#include "integrators/schemes/stepper.hpp"
#include "losses/phase2.hpp"
#include "model/world_model.hpp"
#include "train/instruments.hpp"

namespace cwm::train {

// One sample's R sub-step.
struct CurlSample {
  double T = 0, angle = 0, ratio = 1, friction = 0;
  bool reflect = false;
};

// ||T||_F for row b of an R sub-step that rotated: |c| ||F_b||_F with c = (tau/2) beta lambda^-2(z_b),
// from the dense curl or, for a plane-form curl, from sum_ij F_ij^2 = 2 sum_k S_k^2.
template <class T>
double generator_norm(const SubStepEvent<T>& e, Index b) {
  const StepParams& par = e.c.params();
  const double c = std::abs(e.tau / 2.0 * par.beta_curl *
                            value_of(inverse_metric_at(T(e.z().row(b).squaredNorm()), par.geometry())));
  if (const std::vector<CurlPlane>* planes = e.planes()) {
    double s2 = 0;
    for (const CurlPlane& pl : *planes) s2 += 2.0 * pl.strength * pl.strength;
    return c * std::sqrt(s2);
  }
  return c * value_of(T(e.curl().row(b).norm()));
}

// Appends one CurlSample per sample and R sub-step that rotated (rotation on, field with a curl).
template <class T>
class CurlObserver {
 public:
  explicit CurlObserver(std::vector<CurlSample>& out) : out_(out) {}
  void before(const SubStepEvent<T>& e) {
    if (e.letter() == 'R') p_minus_ = e.p();
  }
  void after(const SubStepEvent<T>& e) {
    if (e.letter() != 'R' || !e.rotated()) return;
    const Mat<T>& p_plus = e.p();
    for (Index b = 0; b < p_plus.rows(); ++b) {
      const double n_minus = value_of(T(p_minus_.row(b).norm())), n_plus = value_of(T(p_plus.row(b).norm()));
      const double dot = value_of(T(p_minus_.row(b).dot(p_plus.row(b))));
      CurlSample s;
      s.T = generator_norm(e, b);
      if (n_minus > 0 && n_plus > 0) {
        s.angle = std::acos(std::clamp(dot / (n_minus * n_plus), -1.0, 1.0));
        s.ratio = n_plus / n_minus;
        s.friction = -std::log(s.ratio) / e.tau;
      }
      s.reflect = dot < 0;
      out_.push_back(s);
    }
  }

 private:
  std::vector<CurlSample>& out_;
  Mat<T> p_minus_;
};

// Quantiles of the records (NaN when nothing rotated).
struct CurlInstruments {
  double T_q05 = 0, T_q50 = 0, T_q95 = 0, T_max = 0;
  double angle_q50 = 0, angle_q95 = 0, angle_max = 0;
  double ratio_min = 0, ratio_q05 = 0, ratio_q50 = 0, ratio_q95 = 0, ratio_max = 0;
  double friction_q50 = 0, friction_q95 = 0;
  double reflect_fraction = 0;

  // (name, value) in CSV column order, names prefixed curl_.
  std::vector<std::pair<std::string, double>> named() const;
};

CurlInstruments summarize_curl(const std::vector<CurlSample>& samples);

// Every R sub-step of one forward rollout of `m` (which must run without jumps, the Phase-2 setup)
// on `batch` with step parameters `par` (the rotation variant among them).
std::vector<CurlSample> record_curl(const WorldModel<double>& m, const Phase2Batch& batch, NoiseSource<double>& noise,
                                    const StepParams& par);

// The rollout instruments and the curl instruments of the same single rollout.
struct RolloutReadings {
  Instruments rollout;
  CurlInstruments curl;
};
RolloutReadings evaluate_with_curl(const WorldModel<double>& m, const Phase2Batch& batch, NoiseSource<double>& noise,
                                   const StepParams& par);

}  // namespace cwm::train
