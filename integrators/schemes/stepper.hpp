// Runs one step of a scheme on a batch (z, p) in a force field.
//
// The stepper caches the field's values at the current positions: a kick at an unchanged position
// reuses its evaluation (the reference evaluates twice at the same z; the results are identical),
// so the seed scheme costs one field evaluation per step plus one curl, and so does every preset
// whose last momentum sub-steps meet the first ones of the next step at the same z. The cache
// survives between steps. Any change to z, to the field's context (chart weights, action) or to
// the batch made outside the stepper must be followed by invalidate().
//
// The sub-step variants and the metric are StepParams members; StepParams{} with seed_scheme()
// is the reference's step; apply_variants() in schemes/presets.hpp sets them from a preset's
// defaults.
//
// What each letter does is the forward column of the letter table (letter_forwards.hpp); the
// stepper only dispatches and keeps the cache. An observer (step_observer.hpp) sees every
// sub-step before and after it runs; without one (NoSubStepObserver, the default) the calls
// compile away. The free integrate() (integrate.hpp) is the step loop.
#pragma once
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "integrators/fields/field.hpp"
#include "integrators/schemes/letter_forwards.hpp"
#include "random/noise.hpp"
#include "integrators/schemes/scheme.hpp"
#include "integrators/schemes/step_observer.hpp"

namespace cwm {

struct StepParams {
  double h = 0.01;
  double gamma = 1.0;
  double T_c = 0.0;
  double beta_curl = 0.0;
  double F_max = 0.0;   // 0: no force squashing
  double V_alg = 0.0;   // 0: no velocity squashing
  double cf_max = 0.0;  // 0: no conformal-factor cap
  bool rotation_on = true;
  RotationVariant rotation = RotationVariant::BorisReference;
  DriftVariant drift = DriftVariant::Seed;
  KickVariant kick = KickVariant::Squashed;  // squashed: psi_Fmax when F_max > 0; plain: never
  Metric metric = Metric::Poincare;
  MetricFactors factors = MetricFactors::Reference;  // see substeps/metric.hpp
  std::optional<double> c2_override;  // the supervised integration runs with c2 = 0
  double risk_metric_alpha = 0.0;     // > 0: the risk-adaptive factor of substeps/risk_metric.hpp

  Geometry geometry() const { return {metric, factors}; }
};

// The reference's CFL constants (REFERENCE.md 4) from min_length l, step h, friction, T_c, D.
struct CflBounds {
  double V_alg = 0, F_max = 0, cf_max = 0;
};
inline CflBounds cfl_bounds(double min_length, double h, double gamma, double T_c, int D) {
  if (!(min_length > 0)) return {};
  const double c2 = ou_coefficients(gamma, h, T_c).c2;
  return {min_length / h, 2.0 * gamma * min_length / h,
          std::max(2.0 * min_length / (std::max(c2, 1e-12) * std::sqrt(double(D)) * h), 2.0)};
}

template <class T>
class Stepper;

// The view of one step that a letter's forward and an observer get: the state, the field, the
// noise, the parameters and the stepper's cache of field values at the current z.
template <class T>
class SubStepContext {
 public:
  SubStepContext(Stepper<T>& s, Mat<T>& z, Mat<T>& p, const Field<T>& field, NoiseSource<T>& noise, bool with_phi)
      : s_(s), z_(z), p_(p), field_(field), noise_(noise), with_phi_(with_phi) {}

  Mat<T>& z() { return z_; }
  Mat<T>& p() { return p_; }
  const Mat<T>& z() const { return z_; }
  const Mat<T>& p() const { return p_; }
  const Field<T>& field() const { return field_; }
  NoiseSource<T>& noise() { return noise_; }
  const StepParams& params() const { return s_.par_; }

  // The field's values at z, evaluated unless cached (each evaluation is counted).
  const FieldValues<T>& values() const {
    s_.ensure_values(z_, field_, with_phi_);
    return s_.values_;
  }
  // The net (squashed) kick of values(); call values() first.
  const Mat<T>& net_kick() const { return s_.kick_; }
  // The curl at z: planes() for a plane-form curl, curl() [B, D*D] otherwise; ensure_curl() first.
  void ensure_curl() { s_.ensure_curl(z_, field_); }
  const std::vector<CurlPlane>* planes() const { return s_.planes_; }
  const Mat<T>& curl() const { return s_.curl_; }
  bool curl_valid() const { return s_.curl_valid_; }
  // The risk-adaptive metric's per-row scale s for this step (substeps/risk_metric.hpp), or
  // nullptr when risk_metric_alpha is 0: the drifts and the thermostat multiply lambda by it.
  const Vec<T>* risk_scale() const { return s_.risk_scale_now_; }
  // z has moved: the cached values and curl are stale.
  void positions_moved() { s_.invalidate(); }
  // The thermostat's normals of the last O sub-step.
  Mat<T>& xi() { return s_.xi_; }
  const Mat<T>& xi() const { return s_.xi_; }

 private:
  Stepper<T>& s_;
  Mat<T>& z_;
  Mat<T>& p_;
  const Field<T>& field_;
  NoiseSource<T>& noise_;
  bool with_phi_;
};

// The forward of a letter on the flat harmonic oscillator (the sampling study's linear step);
// nullptr for an unknown letter.
inline HarmonicMap harmonic_map(char symbol) {
  const std::size_t i = letter_index(symbol);
  return i < kLetters.size() ? kLetterForwards<SubStepContext<double>>[i].harmonic : nullptr;
}

template <class T>
class Stepper {
  using Context = SubStepContext<T>;
  static_assert(forwards_match_letters<Context>(), "letter_forwards.hpp and schemes/letters.hpp disagree");

 public:
  Stepper(Scheme scheme, StepParams params) : scheme_(std::move(scheme)), par_(params) {
    for (const SubStep& st : scheme_.steps) {
      const std::size_t i = letter_index(st.op);
      if (i == kLetters.size()) throw std::invalid_argument(std::string("unknown sub-step '") + st.op + "'");
      forwards_.push_back(kLetterForwards<Context>[i].apply);
    }
  }

  const Scheme& scheme() const { return scheme_; }
  const StepParams& params() const { return par_; }
  void invalidate() { values_valid_ = phi_valid_ = curl_valid_ = false; }

  // Field evaluations so far (force/control/phi, and curl), for cost accounting.
  long force_evaluations() const { return force_evals_; }
  long curl_evaluations() const { return curl_evals_; }

  // One step. Returns phi [B, 1] at the final positions. `observer` sees every sub-step.
  template <class Observer = NoSubStepObserver>
  Mat<T> step(Mat<T>& z, Mat<T>& p, const Field<T>& field, NoiseSource<T>& noise, Observer&& observer = {}) {
    static_assert(!std::is_pointer_v<std::remove_cvref_t<Observer>>,
                  "an observer is an object with before()/after() (the Hodge diagnostic: HodgeObserver<T>(h))");
    run(z, p, field, noise, true, observer);
    ensure_values(z, field, true);
    return values_.phi;
  }

  // One step without phi: for schemes that end with a drift (ABOBA) this saves the field
  // evaluation that step() needs for phi, and the kicks evaluate the field without its phi
  // (Field::evaluate_forces). z and p are those step() gives.
  template <class Observer = NoSubStepObserver>
  void advance(Mat<T>& z, Mat<T>& p, const Field<T>& field, NoiseSource<T>& noise, Observer&& observer = {}) {
    static_assert(!std::is_pointer_v<std::remove_cvref_t<Observer>>,
                  "an observer is an object with before()/after() (the Hodge diagnostic: HodgeObserver<T>(h))");
    run(z, p, field, noise, false, observer);
  }

  // The field's values at the current z (evaluating if the cache is stale).
  const FieldValues<T>& values(const Mat<T>& z, const Field<T>& field) {
    ensure_values(z, field, true);
    return values_;
  }

 private:
  friend class SubStepContext<T>;

  template <class Observer>
  void run(Mat<T>& z, Mat<T>& p, const Field<T>& field, NoiseSource<T>& noise, bool with_phi, Observer& observer) {
    // The risk-adaptive scale is taken once, at the step's starting point (REFERENCE.md 8).
    risk_scale_now_ = par_.risk_metric_alpha > 0 ? &risk_scale_at(z, field, with_phi) : nullptr;
    Context c(*this, z, p, field, noise, with_phi);
    for (std::size_t i = 0; i < forwards_.size(); ++i) {
      const SubStep& s = scheme_.steps[i];
      const double tau = s.fraction * par_.h;
      if constexpr (observes_before<Observer, T>) observer.before(SubStepEvent<T>{int(i), s, tau, c});
      forwards_[i](c, tau);
      if constexpr (observes_after<Observer, T>) observer.after(SubStepEvent<T>{int(i), s, tau, c});
    }
  }

  // Evaluates the field at z unless the cache holds its values there (with phi if asked). A
  // cache filled without phi is completed by a full evaluation, which counts as one more.
  void ensure_values(const Mat<T>& z, const Field<T>& field, bool with_phi) {
    if (values_valid_ && (phi_valid_ || !with_phi)) return;
    if (with_phi)
      field.evaluate(z, values_);
    else
      field.evaluate_forces(z, values_);
    kick_ = net_kick(values_, par_.F_max, par_.kick);
    values_valid_ = true;
    phi_valid_ = with_phi;
    ++force_evals_;
  }
  // The risk-adaptive metric's s at the step's starting point z (from the force there and, when the
  // step rotates, the curl there), kept for the whole step.
  const Vec<T>& risk_scale_at(const Mat<T>& z, const Field<T>& field, bool with_phi) {
    if (par_.metric == Metric::Flat) throw std::invalid_argument("the risk-adaptive metric is defined on the Poincare ball only");
    ensure_values(z, field, with_phi);
    const Mat<T>* F = nullptr;
    Mat<T> dense;
    if (par_.rotation_on && field.has_curl()) {
      ensure_curl(z, field);
      if (planes_) dense = dense_curl<T>(*planes_, z.rows(), z.cols());
      F = planes_ ? &dense : &curl_;
    }
    risk_scale_ = risk_scale(risk_tensor(z, values_.force, F, par_.geometry()), par_.risk_metric_alpha);
    return risk_scale_;
  }
  // A curl in plane form (Field::curl_planes()) is constant: nothing to evaluate, and the
  // rotation works on the planes. It still counts as one evaluation, so costs compare across fields.
  void ensure_curl(const Mat<T>& z, const Field<T>& field) {
    if (curl_valid_) return;
    planes_ = field.curl_planes();
    if (!planes_) field.curl(z, curl_);
    curl_valid_ = true;
    ++curl_evals_;
  }

  Scheme scheme_;
  StepParams par_;
  std::vector<void (*)(Context&, double)> forwards_;  // one per sub-step, from the letter table
  FieldValues<T> values_;
  Mat<T> kick_, curl_, xi_;
  Vec<T> risk_scale_;
  const Vec<T>* risk_scale_now_ = nullptr;  // &risk_scale_ during a step with the risk metric
  const std::vector<CurlPlane>* planes_ = nullptr;
  bool values_valid_ = false, phi_valid_ = false, curl_valid_ = false;
  long force_evals_ = 0, curl_evals_ = 0;
};

}  // namespace cwm
