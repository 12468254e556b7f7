// Strong error runs and references (strong_error.hpp), as the convergence study computes them.
#include "common/strong_error.hpp"

#include <algorithm>
#include <cmath>

#include "common/cpu_clock.hpp"
#include "common/csv.hpp"
#include "integrators/schemes/integrate.hpp"
#include "random/noise.hpp"
#include "integrators/reference/solvers.hpp"

namespace cwm::study {

namespace ref = cwm::reference;

void ScaledField::evaluate(const Mat<double>& z, FieldValues<double>& out) const {
  inner().evaluate(z, out);
  out.force *= s_, out.control *= s_, out.phi *= s_;
}
std::string ScaledField::name() const { return inner().name() + "*" + format_double(s_); }

StrongReference solve_strong_reference(const Field<double>& base, const ContinuousSystem& sys, double gamma,
                                       double beta, const Start& s, double t_end, double rtol, double atol) {
  const ScaledField field(base, sys.force_scale);
  ref::ModelParams mp;
  mp.kind = sys.kind;
  mp.metric = ref::MetricKind::poincare;
  mp.gamma = sys.frictionless ? 0.0 : gamma;
  mp.beta_curl = beta;
  const ref::ContinuousModel model(field, mp);
  std::vector<double> times;
  for (int i = 1; i <= 16; ++i) times.push_back(t_end * i / 16.0);
  const ref::Solution a = ref::solve(model, "cvode-adams", s.z0, s.p0, t_end, rtol, atol, times);
  const ref::Solution b = ref::solve(model, "arkode-erk", s.z0, s.p0, t_end, rtol, atol);
  StrongReference r{a.z, a.p, (a.z - b.z).rowwise().norm().maxCoeff(), 1, 0, a.rhs_evals + b.rhs_evals};
  for (const Mat<double>& z : a.z_at)
    for (Index i = 0; i < z.rows(); ++i) {
      r.r_min = std::min(r.r_min, z.row(i).norm());
      r.r_max = std::max(r.r_max, z.row(i).norm());
    }
  return r;
}

HalvingRuns run_halvings(const Scheme& scheme, const SchemeVariants& variants, const Field<double>& field,
                         double gamma, double beta, const Start& s, double t_end, int k_min, int k_max) {
  HalvingRuns r;
  ZeroNoise<double> noise;
  for (int k = k_min; k <= k_max; ++k) {
    StepParams par;
    par.h = std::ldexp(1.0, -k);
    par.gamma = gamma;
    par.T_c = 0.0;
    par.beta_curl = beta;
    apply_variants(par, variants);
    Stepper<double> stepper(scheme, par);
    Mat<double> z = s.z0, p = s.p0;
    const long n = std::lround(t_end / par.h);
    const double t0 = thread_cpu_seconds();
    integrate(stepper, z, p, field, noise, n);
    r.cpu_seconds.push_back(thread_cpu_seconds() - t0);
    r.z.push_back(z), r.p.push_back(p);
    r.steps.push_back(n), r.force_evals.push_back(stepper.force_evaluations());
    r.curl_evals.push_back(stepper.curl_evaluations());
  }
  return r;
}

double strong_error(const Mat<double>& z, const Mat<double>& z_ref) { return (z - z_ref).rowwise().norm().maxCoeff(); }

}  // namespace cwm::study
