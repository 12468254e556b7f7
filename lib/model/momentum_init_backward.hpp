// Reverse mode of momentum_init (momentum_init.hpp): dp [B, D] -> the effective weight's
// cotangent and (dz non-null) dz += J^T dp through z W^T and lambda(z)^2.
#pragma once
#include "geometry/poincare_backward.hpp"
#include "model/model_plans_backward.hpp"
#include "model/momentum_init.hpp"

namespace cwm {

template <class T>
void momentum_init_backward(const WorldModelPlans<T>& P, const Mat<T>& z, const Mat<T>& dp, WorldModelPlanGrads<T>& pg,
                            Mat<T>* dz) {
  const Vec<T> l = geom::conformal_factor(z);
  const Mat<T>& W = P.momentum_W;
  const Mat<T> zw = z * W.transpose();
  const Mat<T> dpre = geom::scale_rows(Vec<T>(l.array() * l.array()), dp);
  pg.dmomentum_eff.noalias() += dpre.transpose() * z;
  if (!dz) return;
  dz->noalias() += dpre * W;
  Vec<T> dl(z.rows());
  for (Index b = 0; b < z.rows(); ++b) dl(b) = T(2) * l(b) * dp.row(b).dot(zw.row(b));
  geom::conformal_factor_vjp(z, dl, *dz);
}

}  // namespace cwm
