// Reverse mode of the plan-based attention (attention.hpp).
//
// Two levels, mirroring the forward: attend_backward takes the cotangent of one attend() call's
// output and accumulates the cotangents of the plan tensors (S, O, lambda_chart) and of the call's
// inputs (the query features phi(z), the conformal factor lambda(z), the chart weights rw); a
// rollout makes many calls, so plan cotangents accumulate over all of them. make_plan_backward
// then carries the accumulated plan cotangents to the weights once (matrix-product chain rule).
#pragma once
#include <vector>

#include "geometry/poincare_backward.hpp"
#include "nn/attention.hpp"

namespace cwm::nn {

template <class T>
struct AttentionPlanGrad {
  Mat<T> dS, dO;
  Vec<T> dlambda_chart;
  AttentionPlanGrad() = default;
  explicit AttentionPlanGrad(const AttentionPlan<T>& P)
      : dS(Mat<T>::Zero(P.S.rows(), P.S.cols())), dO(Mat<T>::Zero(P.O.rows(), P.O.cols())),
        dlambda_chart(Vec<T>::Zero(P.K)) {}
};

// The cotangents of one attend() call's inputs, accumulated by attend_backward.
template <class T>
struct AttendInputGrad {
  Mat<T>* dphi = nullptr;  // [B, D + D^2] query features
  Vec<T>* dlz = nullptr;   // [B] conformal factor of the query point
  Mat<T>* drw = nullptr;   // [B, K] chart weights (may be null: constants)
};

// One attend(P, z, a, rw, phi) call with result R and basis scores G = phi S; dOut [B, out].
template <class T>
void attend_backward(const AttentionPlan<T>& P, const Vec<T>& lz, const Mat<T>* a, const Mat<T>* rw, const Mat<T>& phi,
                     const AttentionResult<T>& R, const Mat<T>& G, const Mat<T>& dOut, AttentionPlanGrad<T>& pg,
                     AttendInputGrad<T> in) {
  const Index B = G.rows(), A = P.A, K = P.K, nb = P.nb(), n = A + K;
  const T sqrt_d = P.sqrt_d;
  Mat<T> C(B, nb);
  for (Index b = 0; b < B; ++b) {
    for (Index i = 0; i < A; ++i) {
      C(b, i) = R.weights(b, i) * (*a)(b, i);
      C(b, A + i) = R.weights(b, i);
    }
    for (Index k = 0; k < K; ++k) C(b, 2 * A + k) = R.weights(b, A + k) * (*rw)(b, k);
  }
  pg.dO.noalias() += C.transpose() * dOut;
  const Mat<T> dC = dOut * P.O.transpose();  // [B, nb]
  Mat<T> dG(B, nb);
  RowVec<T> dw(n), ds(n);
  for (Index b = 0; b < B; ++b) {
    for (Index i = 0; i < A; ++i) dw(i) = dC(b, i) * (*a)(b, i) + dC(b, A + i);
    for (Index k = 0; k < K; ++k) {
      dw(A + k) = dC(b, 2 * A + k) * (*rw)(b, k);
      if (in.drw) (*in.drw)(b, k) += dC(b, 2 * A + k) * R.weights(b, A + k);
    }
    // softmax: ds = w (dw - <w, dw>)
    const T wdw = R.weights.row(b).dot(dw);
    for (Index j = 0; j < n; ++j) ds(j) = R.weights(b, j) * (dw(j) - wdw);
    // score_act_i = (lz / lq) raw_i inv, score_chart_k = (lambda_k / lq) raw_k inv with
    // lq = lz + 1e-6, inv = 1 / (sqrt_d / lz + 1e-8).
    const T l = lz(b), lq = l + T(1e-6), den = sqrt_d / l + T(1e-8), inv = T(1) / den;
    const T f_act = (l / lq) * inv;
    const T dinv_dl = (sqrt_d / (l * l)) * inv * inv;
    const T dfact_dl = (T(1e-6) / (lq * lq)) * inv + (l / lq) * dinv_dl;  // d(lz/lq)/dlz = 1e-6/lq^2
    T dl = T(0);
    for (Index i = 0; i < A; ++i) {
      const T raw = (*a)(b, i) * G(b, i) + G(b, A + i);
      dG(b, i) = ds(i) * f_act * (*a)(b, i);
      dG(b, A + i) = ds(i) * f_act;
      dl += ds(i) * raw * dfact_dl;
    }
    for (Index k = 0; k < K; ++k) {
      const T lam = P.lambda_chart(k), r = (*rw)(b, k), g = G(b, 2 * A + k);
      const T f = (lam / lq) * inv;
      dG(b, 2 * A + k) = ds(A + k) * f * r;
      if (in.drw) (*in.drw)(b, k) += ds(A + k) * f * g;
      pg.dlambda_chart(k) += ds(A + k) * (T(1) / lq) * r * g * inv;
      // d/dlz of (lam / lq) inv = lam (-inv / lq^2 + dinv_dl / lq)
      dl += ds(A + k) * r * g * lam * (-inv / (lq * lq) + dinv_dl / lq);
    }
    if (in.dlz) (*in.dlz)(b) += dl;
  }
  pg.dS.noalias() += phi.transpose() * dG;
  if (in.dphi) in.dphi->noalias() += dG * P.S.transpose();
}

// phi(z) = [z, vec(z z^T)]: dz += J^T dphi.
template <class T>
void query_features_backward(const Mat<T>& z, const Mat<T>& dphi, Mat<T>& dz) {
  const Index B = z.rows(), D = z.cols();
  dz += dphi.leftCols(D);
  for (Index b = 0; b < B; ++b) {
    const Eigen::Map<const Mat<T>> Q(dphi.row(b).data() + D, D, D);  // dphi of z_i z_j at (i, j)
    dz.row(b) += z.row(b) * (Q + Q.transpose()).transpose();
  }
}

// Cotangents of the weights make_plan read (same layout as its arguments).
template <class T>
struct PlanWeightGrads {
  Mat<T>* dz_embed_eff = nullptr;  // [d, D]
  Attention<T>* datt = nullptr;    // key, value, output, query.{W_Q, W_Qz, W_Q_gamma}
  ActionTokenizer<T>* dactions = nullptr;
  ChartTokenizer<T>* dcharts = nullptr;
  std::vector<Mat<T>*> dheads_eff;  // one per head, same order as make_plan's heads_eff
};

// Carries accumulated plan cotangents to the weights: dX += ... for every X make_plan read.
template <class T>
void make_plan_backward(const Mat<T>& z_embed_eff, const Attention<T>& att, const ActionTokenizer<T>* actions,
                        const ChartTokenizer<T>* charts, const std::vector<const Mat<T>*>& heads_eff,
                        const AttentionPlan<T>& P, const AttentionPlanGrad<T>& pg, const PlanWeightGrads<T>& out) {
  const Index d = att.key.rows(), D = P.D, nb = P.nb(), A = P.A, K = P.K;
  Mat<T> basis(nb, d);
  if (actions) {
    basis.topRows(A) = actions->weight;
    basis.middleRows(A, A) = actions->pos_embed;
  }
  if (charts) basis.bottomRows(K) = charts->chart_embeddings;
  Mat<T> Q(d, D + D * D);
  Q.leftCols(D) = att.query.W_Q * z_embed_eff + att.query.W_Qz;
  Q.rightCols(D * D) = att.query.W_Q_gamma;
  const Mat<T> keys = basis * att.key.transpose();
  Index out_rows = 0;
  for (const Mat<T>* h : heads_eff) out_rows += h->rows();
  Mat<T> H(out_rows, d);
  Index r = 0;
  for (const Mat<T>* h : heads_eff) {
    H.middleRows(r, h->rows()) = *h;
    r += h->rows();
  }
  const Mat<T> values = basis * att.value.transpose();
  const Mat<T> M = H * att.output;  // O = values M^T

  // S^T = keys Q
  const Mat<T> dSt = pg.dS.transpose();  // [nb, D + D^2]
  const Mat<T> dkeys = dSt * Q.transpose();
  const Mat<T> dQ = keys.transpose() * dSt;  // [d, D + D^2]
  Mat<T> dbasis = dkeys * att.key;
  Attention<T>& da = *out.datt;
  da.key.noalias() += dkeys.transpose() * basis;
  const auto dQl = dQ.leftCols(D);
  da.query.W_Q.noalias() += dQl * z_embed_eff.transpose();
  da.query.W_Qz += dQl;
  da.query.W_Q_gamma += dQ.rightCols(D * D);
  if (out.dz_embed_eff) out.dz_embed_eff->noalias() += att.query.W_Q.transpose() * dQl;

  const Mat<T> dvalues = pg.dO * M;                // [nb, d]
  const Mat<T> dM = pg.dO.transpose() * values;    // [out, d]
  const Mat<T> dH = dM * att.output.transpose();   // [out, d]
  da.output.noalias() += H.transpose() * dM;
  da.value.noalias() += dvalues.transpose() * basis;
  dbasis.noalias() += dvalues * att.value;
  r = 0;
  for (size_t i = 0; i < heads_eff.size(); ++i) {
    const Index rows = heads_eff[i]->rows();
    if (out.dheads_eff[i]) *out.dheads_eff[i] += dH.middleRows(r, rows);
    r += rows;
  }
  if (actions && out.dactions) {
    out.dactions->weight += dbasis.topRows(A);
    out.dactions->pos_embed += dbasis.middleRows(A, A);
  }
  if (charts && out.dcharts) {
    out.dcharts->chart_embeddings += dbasis.bottomRows(K);
    // lambda_chart = conformal_factor(project_to_ball(centers))
    const Mat<T> pc = geom::project_to_ball(charts->chart_centers);
    Mat<T> dpc = Mat<T>::Zero(pc.rows(), pc.cols());
    geom::conformal_factor_vjp(pc, pg.dlambda_chart, dpc);
    geom::project_to_ball_vjp(charts->chart_centers, dpc, out.dcharts->chart_centers);
  }
}

}  // namespace cwm::nn
