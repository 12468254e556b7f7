// Reverse mode of the risk-adaptive scale (risk_metric.hpp, REFERENCE.md 8):
// s = 1 + alpha ||T||_F with T = f f^T + (M - tr(M)/4 I), M = F (lambda^-2(z) F).
#pragma once
#include "geometry/poincare.hpp"
#include "geometry/poincare_backward.hpp"
#include "integrators/substeps/risk_metric.hpp"

namespace cwm {

// Given ds [B] and the forward T (`risk`, risk_tensor(z, force, F)): dforce, dF (when F is
// non-null) and dz += J^T ds.
inline void risk_scale_backward(const Mat<double>& z, const Mat<double>& force, const Mat<double>* F,
                                const Mat<double>& risk, double alpha, const Vec<double>& ds, Mat<double>& dforce,
                                Mat<double>* dF, Mat<double>& dz) {
  const Index B = z.rows(), D = z.cols();
  const Vec<double> l = geom::lambda_inv_sq(z);
  Vec<double> dl = Vec<double>::Zero(B);
  for (Index b = 0; b < B; ++b) {
    const double nT = risk.row(b).norm();
    if (!(nT > 0)) continue;  // T = 0: the norm has no derivative there; s is at its minimum 1
    Mat<double> dT(D, D);
    for (Index i = 0; i < D; ++i)
      for (Index j = 0; j < D; ++j) dT(i, j) = ds(b) * alpha * risk(b, i * D + j) / nT;
    // T = f f^T + (M - tr(M)/4 I)
    const Vec<double> f = force.row(b).transpose();
    dforce.row(b) += ((dT + dT.transpose()) * f).transpose();
    if (!F) continue;
    Mat<double> dM = dT;
    dM.diagonal().array() -= dT.trace() / 4.0;
    // M = F (l F)
    Mat<double> Fb(D, D);
    for (Index i = 0; i < D; ++i)
      for (Index j = 0; j < D; ++j) Fb(i, j) = (*F)(b, i * D + j);
    const Mat<double> dFb = l(b) * (dM * Fb.transpose() + Fb.transpose() * dM);
    for (Index i = 0; i < D; ++i)
      for (Index j = 0; j < D; ++j) (*dF)(b, i * D + j) += dFb(i, j);
    dl(b) = (dM.array() * (Fb * Fb).array()).sum();
  }
  if (F) geom::lambda_inv_sq_vjp(z, dl, dz);
}

}  // namespace cwm
