// The curl-size penalty, the optional Phase-2 loss term `curl_size` (weight w_curl_size, 0 by
// default: then the term is neither computed nor reported, and the loss is the reference's): the
// mean over samples, horizon steps and R sub-steps of ||T||_F^2, where
// T = (tau/2) beta lambda^-2(z) F(z) is the Boris generator the R sub-step rotates with
// (rotation_generator in integrators/substeps/rotation.hpp). It penalises the size of the learned
// curl in the units that decide what the discrete rotation does (|T| >> 1 has no continuous-time
// meaning at the step h; issue 14), whatever the rotation variant.
//
// The forward is given once per R sub-step (curl_size_sum) and by an observer of a Stepper rollout
// (CurlSizeObserver, for the templated loss); the reverse pass (curl_size_backward) is what the
// taped loss seeds into every R sub-step (grad::SegmentSeeds::dcurl_size).
#pragma once
#include "geometry/poincare_backward.hpp"
#include "integrators/schemes/step_observer.hpp"
#include "integrators/substeps/metric.hpp"

namespace cwm::loss {

// sum over rows b of ||T_b||_F^2 = c_b^2 ||F_b||^2 with c_b = (tau/2) beta lambda^-2(z_b), for a
// curl F [B, D*D] at z [B, D] (default: the reference's metric, the one the trained step uses).
template <class T>
T curl_size_sum(const Mat<T>& z, const Mat<T>& F, double tau, double beta, Geometry g = Metric::Poincare) {
  const T kc = T(tau / 2.0 * beta);
  T acc = T(0);
  for (Index b = 0; b < z.rows(); ++b) {
    const T c = kc * inverse_metric_at(T(z.row(b).squaredNorm()), g);
    acc += c * c * F.row(b).squaredNorm();
  }
  return acc;
}

// Reverse pass of w * curl_size_sum(z, F, tau, beta): dF, dz += its gradient.
// d/dF_b = 2 c_b^2 F_b; d/d lambda^-2(z_b) = 2 c_b kc ||F_b||^2.
inline void curl_size_backward(const Mat<double>& z, const Mat<double>& F, double tau, double beta, double w,
                               Mat<double>& dF, Mat<double>& dz) {
  const double kc = tau / 2.0 * beta;
  const Vec<double> li2 = geom::lambda_inv_sq(z);
  Vec<double> dli2(z.rows());
  for (Index b = 0; b < z.rows(); ++b) {
    const double c = kc * li2(b);
    dF.row(b) += (w * 2.0 * c * c) * F.row(b);
    dli2(b) = w * 2.0 * c * kc * F.row(b).squaredNorm();
  }
  geom::lambda_inv_sq_vjp(z, dli2, dz);
}

// Sums curl_size_sum over the R sub-steps of a rollout and counts them (per sample), so that
// mean() is the term. Plane-form curls (analytic fields) count with sum F_ij^2 = 2 sum S^2.
template <class T>
struct CurlSizeObserver {
  T sum = T(0);
  double count = 0;  // R sub-steps times samples

  template <class E>
  void after(const E& e) {
    if (e.letter() != 'R') return;
    const Index B = e.z().rows();
    count += double(B);
    if (!e.rotated()) return;
    const double beta = e.c.params().beta_curl;
    const Geometry g = e.c.params().geometry();
    if (const auto* planes = e.planes()) {
      double s2 = 0;
      for (const CurlPlane& pl : *planes) s2 += 2.0 * pl.strength * pl.strength;
      const T kc = T(e.tau / 2.0 * beta);
      for (Index b = 0; b < B; ++b) {
        const T c = kc * inverse_metric_at(T(e.z().row(b).squaredNorm()), g);
        sum += c * c * T(s2);
      }
      return;
    }
    sum += curl_size_sum(e.z(), e.curl(), e.tau, beta, g);
  }
  T mean() const { return count > 0 ? sum / T(count) : T(0); }
};

}  // namespace cwm::loss
