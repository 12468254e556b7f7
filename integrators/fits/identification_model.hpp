// The integrator as a function of its physical parameters, for any scalar T (double, ceres::Jet),
// so that Ceres can differentiate whole rollouts with respect to gamma, alpha, beta_curl and the
// kick weight (physical_params.hpp).
//
// The rollout is the library's own Stepper<T>, unchanged; the parameters enter where the library
// keeps them, expressed so that they may be Jets:
//   alpha, kick weight  through the field: force = s (alpha dU + f_known), control = s u_known with
//                       s = kick_weight / (sum of the scheme's B weights). Scaling every kick by s
//                       is the same as scaling every B weight by s because the identification runs
//                       without CFL squashing (F_max = 0, where the kick is linear in the force).
//   beta_curl           through the field's curl, F = beta_curl F_known, with the stepper's
//                       beta_curl = 1: the rotation only ever uses the product beta F.
//   gamma               the O sub-steps, which at T_c = 0 are exactly p <- exp(-gamma tau) p (the
//                       library's thermostat with c2 = 0); the scheme is cut at each O and the
//                       pieces in between run through Stepper<T>.
// T_c = 0 makes the trajectories deterministic, which identification needs.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "integrators/fields/analytic.hpp"
#include "integrators/fields/field_spec.hpp"
#include "random/noise.hpp"
#include "integrators/schemes/presets.hpp"
#include "integrators/schemes/stepper.hpp"

namespace cwm::fits {

// A scheme and its variants, as `cwm simulate` resolves them, with the step h.
struct IdentificationScheme {
  std::string name;  // a preset or a scheme string
  Scheme scheme;
  SchemeVariants variants;
  double h = 0.05;
  double kick_total = 1;  // sum of the B weights
};
IdentificationScheme make_identification_scheme(const std::string& name_or_text, double h);

// The stepper parameters shared by data generation and the model: T_c = 0, no CFL bounds.
StepParams identification_step_params(const IdentificationScheme& s, double gamma, double beta_curl);

// force = s (alpha dU + known force), control = s known control, curl = beta known curl.
template <class T>
class ParametrizedField final : public Field<T> {
 public:
  ParametrizedField(const Field<T>* known, int dim, T alpha, T beta, T kick_scale)
      : known_(known), drive_(dim, 1.0), alpha_(alpha), beta_(beta), s_(kick_scale) {}
  int dim() const override { return drive_.dim(); }
  void evaluate(const Mat<T>& z, FieldValues<T>& out) const override {
    if (known_) {
      known_->evaluate(z, out);
    } else {
      out.force = Mat<T>::Zero(z.rows(), z.cols());
      out.control = Mat<T>::Zero(z.rows(), z.cols());
      out.phi = Mat<T>::Zero(z.rows(), 1);
    }
    out.force = s_ * (alpha_ * drive_.gradient(z) + out.force);
    out.control = s_ * out.control;
    out.phi = alpha_ * drive_.potential(z) + out.phi;
  }
  bool has_curl() const override { return known_ && known_->has_curl(); }
  void curl(const Mat<T>& z, Mat<T>& F) const override {
    known_->curl(z, F);
    F = beta_ * F;
  }
  std::string name() const override { return "identification-model"; }

 private:
  const Field<T>* known_;
  fields::HyperbolicDriveField<T> drive_;
  T alpha_, beta_, s_;
};

// The known part of the force field ("" for none) in scalar type T.
template <class T>
std::unique_ptr<Field<T>> make_known_field(const std::string& spec, int dim) {
  if (spec.empty()) return nullptr;
  return fields::make_field<T>(spec, dim);
}

// Positions after each of `steps` steps from (z0, p0): steps entries [B, D].
// params = (gamma, alpha, beta_curl, kick_weight) as T.
template <class T>
std::vector<Mat<T>> rollout_positions(const IdentificationScheme& s, const Field<T>* known, int dim, const T* params,
                                      const Mat<double>& z0, const Mat<double>& p0, int steps) {
  const T gamma = params[0], alpha = params[1], beta = params[2], kick = params[3];
  const ParametrizedField<T> field(known, dim, alpha, beta, kick / T(s.kick_total));
  // The pieces of the scheme between O sub-steps; an O piece is represented by its fraction.
  struct Piece {
    bool is_o;
    double fraction;
    Scheme sub;
  };
  std::vector<Piece> pieces;
  for (const SubStep& st : s.scheme.steps) {
    if (st.op == 'O') {
      pieces.push_back({true, st.fraction, {}});
    } else {
      if (pieces.empty() || pieces.back().is_o) pieces.push_back({false, 0.0, {s.scheme.name, {}}});
      pieces.back().sub.steps.push_back(st);
    }
  }
  const StepParams par = identification_step_params(s, 0.0, 1.0);
  std::vector<Stepper<T>> steppers;
  for (const Piece& pc : pieces) steppers.emplace_back(pc.is_o ? Scheme{} : pc.sub, par);
  ZeroNoise<T> noise;
  Mat<T> z = cast<T>(z0), p = cast<T>(p0);
  std::vector<Mat<T>> out;
  out.reserve(static_cast<size_t>(steps));
  for (int n = 0; n < steps; ++n) {
    for (size_t k = 0; k < pieces.size(); ++k) {
      if (pieces[k].is_o) {
        using std::exp;
        p = exp(-gamma * T(pieces[k].fraction * s.h)) * p;
      } else {
        steppers[k].invalidate();
        steppers[k].advance(z, p, field, noise);
      }
    }
    out.push_back(z);
  }
  return out;
}

}  // namespace cwm::fits
