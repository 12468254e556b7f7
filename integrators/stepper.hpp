// Runs one step of a scheme on a batch (z, p) in a force field.
//
// The stepper caches the field's values at the current positions: a kick at an unchanged position
// reuses its evaluation (the reference evaluates twice at the same z; the results are identical),
// so the seed scheme costs one field evaluation per step plus one curl. Any change to z, to the
// field's context (chart weights, action) or to the batch made outside the stepper must be
// followed by invalidate().
#pragma once
#include <optional>

#include "integrators/fields/field.hpp"
#include "integrators/noise.hpp"
#include "integrators/schemes/scheme.hpp"
#include "integrators/substeps/drift.hpp"
#include "integrators/substeps/kick.hpp"
#include "integrators/substeps/rotation.hpp"
#include "integrators/substeps/thermostat.hpp"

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
  Metric metric = Metric::Poincare;
  std::optional<double> c2_override;  // the supervised integration runs with c2 = 0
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

// The Hodge diagnostic of the last rotation of a step (REFERENCE.md 4 step 2).
template <class T>
struct HodgeDiagnostics {
  Mat<T> harmonic;                         // [B, D]
  Vec<T> conservative_ratio, solenoidal_ratio, harmonic_ratio;  // [B]
};

template <class T>
HodgeDiagnostics<T> hodge_decompose(const Mat<T>& total, const Mat<T>& cons, const Mat<T>& sol) {
  HodgeDiagnostics<T> d;
  d.harmonic = total - cons - sol;
  const Vec<T> nt = geom::norms(total), nc = geom::norms(cons), ns = geom::norms(sol), nh = geom::norms(d.harmonic);
  const Index B = total.rows();
  d.conservative_ratio.resize(B), d.solenoidal_ratio.resize(B), d.harmonic_ratio.resize(B);
  for (Index b = 0; b < B; ++b) {
    const T den = clamp_min(nt(b), 1e-8);
    d.conservative_ratio(b) = nc(b) / den;
    d.solenoidal_ratio(b) = ns(b) / den;
    d.harmonic_ratio(b) = nh(b) / den;
  }
  return d;
}

template <class T>
class Stepper {
 public:
  Stepper(Scheme scheme, StepParams params) : scheme_(std::move(scheme)), par_(params) {}

  const Scheme& scheme() const { return scheme_; }
  const StepParams& params() const { return par_; }
  void invalidate() { values_valid_ = curl_valid_ = false; }

  // One step. Returns phi [B, 1] at the final positions; fills `hodge` if given.
  Mat<T> step(Mat<T>& z, Mat<T>& p, const Field<T>& field, NoiseSource<T>& noise, HodgeDiagnostics<T>* hodge = nullptr) {
    const double h = par_.h;
    for (const SubStep& s : scheme_.steps) {
      const double tau = s.fraction * h;
      switch (s.op) {
        case 'B':
          ensure_values(z, field);
          kick(p, kick_, tau);
          break;
        case 'R': {
          const Mat<T> p_minus = p;
          if (par_.rotation_on && field.has_curl()) {
            ensure_curl(z, field);
            rotate(p, z, curl_, tau, par_.beta_curl, par_.rotation, par_.metric);
          }
          if (hodge) {
            ensure_values(z, field);
            const Mat<T> f_sol = (p - p_minus) / T(std::max(tau, 1e-8));
            *hodge = hodge_decompose<T>(Mat<T>(values_.force + f_sol), values_.force, f_sol);
          }
          break;
        }
        case 'A':
          drift(z, p, tau, par_.drift, par_.V_alg, par_.metric);
          invalidate();
          break;
        case 'O': {
          OUCoefficients c = ou_coefficients(par_.gamma, tau, par_.T_c);
          if (par_.c2_override) c.c2 = *par_.c2_override;
          thermostat(p, z, c, par_.cf_max, par_.metric, noise);
          break;
        }
        default:
          throw std::invalid_argument(std::string("unknown sub-step '") + s.op + "'");
      }
    }
    ensure_values(z, field);
    return values_.phi;
  }

  // The field's values at the current z (evaluating if the cache is stale).
  const FieldValues<T>& values(const Mat<T>& z, const Field<T>& field) {
    ensure_values(z, field);
    return values_;
  }

 private:
  void ensure_values(const Mat<T>& z, const Field<T>& field) {
    if (values_valid_) return;
    field.evaluate(z, values_);
    kick_ = net_kick(values_, par_.F_max);
    values_valid_ = true;
  }
  void ensure_curl(const Mat<T>& z, const Field<T>& field) {
    if (curl_valid_) return;
    field.curl(z, curl_);
    curl_valid_ = true;
  }

  Scheme scheme_;
  StepParams par_;
  FieldValues<T> values_;
  Mat<T> kick_, curl_;
  bool values_valid_ = false, curl_valid_ = false;
};

}  // namespace cwm
