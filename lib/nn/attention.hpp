// CovariantAttention with its ChristoffelQuery, action and chart tokenizers, evaluated through a
// *plan*: the products of weights that do not depend on the batch, formed once per weight update.
//
// Why a plan. Every context token's feature is linear in a per-sample scalar (a_i for action
// token i, rw_k for chart token k) over a fixed basis: x = a_i w_i + pe_i, or x = rw_k E_k. The
// query is linear in the features phi(z) = [z, vec(z z^T)] (ChristoffelQuery with the z-embedding
// folded in). So each score q . key_j is  phi(z) . S_j  for a precomputed column S_j, and the
// attention output pushed through the output projection and the head is  sum_j c_j O_j  for
// precomputed rows O_j. Per sample the cost is (D + D^2) x n_basis + n_basis x out
// multiply-adds, whatever d_model is; the reference spends O(n d^2) per sample on the same maths.
#pragma once
#include <vector>

#include "core/scalar.hpp"
#include "core/types.hpp"
#include "geometry/poincare.hpp"

namespace cwm::nn {

template <class T>
struct ChristoffelQuery {
  Mat<T> W_Q;        // [d, d]
  Mat<T> W_Qz;       // [d, D]
  Mat<T> W_Q_gamma;  // [d, D*D]  (stored [d, D, D] row-major)
  Mat<T> W_Qv;       // [d, d]     present in the weights, unused: no velocity is passed
  Mat<T> W_Qzv;      // [d, D*D]   likewise
};

template <class T>
struct Attention {
  ChristoffelQuery<T> query;
  Mat<T> key, value, output;  // [d, d] each, y = x W^T, no bias
};

template <class T>
struct ActionTokenizer {
  Mat<T> weight, pos_embed;  // [A, d]
};

template <class T>
struct ChartTokenizer {
  Mat<T> chart_embeddings;  // [K, d]
  Mat<T> chart_centers;     // [K, D]  (used through project_to_ball)
};

// The batch-independent products of one attention and its output heads.
// Basis order: action weights (A), action position embeddings (A), chart embeddings (K).
template <class T>
struct AttentionPlan {
  int D = 0, A = 0, K = 0;
  Mat<T> S;             // [D + D*D, nb]  score of basis token j is phi(z) . S(:, j)
  Mat<T> O;             // [nb, out]      output row of basis token j (all heads side by side)
  Vec<T> lambda_chart;  // [K]            conformal factor at the projected chart centers
  T sqrt_d = T(1);
  int nb() const { return 2 * A + K; }
};

// Forms the plan. z_embed_eff: effective (spectral-normalised) z-embedding [d, D]; heads_eff: the
// effective output heads [out_h, d] in order; `actions` / `charts` may be null (absent context).
template <class T>
AttentionPlan<T> make_plan(const Mat<T>& z_embed_eff, const Attention<T>& att, const ActionTokenizer<T>* actions,
                           const ChartTokenizer<T>* charts, const std::vector<const Mat<T>*>& heads_eff) {
  AttentionPlan<T> P;
  const Index d = att.key.rows();
  P.D = static_cast<int>(z_embed_eff.cols());
  P.A = actions ? static_cast<int>(actions->weight.rows()) : 0;
  P.K = charts ? static_cast<int>(charts->chart_embeddings.rows()) : 0;
  P.sqrt_d = T(std::sqrt(static_cast<double>(d)));
  const Index D = P.D, nb = P.nb();

  Mat<T> basis(nb, d);  // the token features the keys and values are linear in
  if (actions) {
    basis.topRows(P.A) = actions->weight;
    basis.middleRows(P.A, P.A) = actions->pos_embed;
  }
  if (charts) basis.bottomRows(P.K) = charts->chart_embeddings;

  // q = phi(z) Q^T with Q = [W_Q E + W_Qz, W_Q_gamma]  ([d, D + D^2]).
  Mat<T> Q(d, D + D * D);
  Q.leftCols(D) = att.query.W_Q * z_embed_eff + att.query.W_Qz;
  Q.rightCols(D * D) = att.query.W_Q_gamma;
  const Mat<T> keys = basis * att.key.transpose();  // [nb, d]
  P.S = (keys * Q).transpose();                     // [D + D^2, nb]

  Index out = 0;
  for (const Mat<T>* h : heads_eff) out += h->rows();
  Mat<T> H(out, d);
  Index r = 0;
  for (const Mat<T>* h : heads_eff) {
    H.middleRows(r, h->rows()) = *h;
    r += h->rows();
  }
  const Mat<T> values = basis * att.value.transpose();           // [nb, d]
  P.O = values * (H * att.output).transpose();                   // [nb, out]

  if (charts) P.lambda_chart = geom::conformal_factor(geom::project_to_ball(charts->chart_centers));
  return P;
}

// phi(z) = [z, vec(z z^T)] one row a sample.
template <class T>
Mat<T> query_features(const Mat<T>& z) {
  const Index B = z.rows(), D = z.cols();
  Mat<T> phi(B, D + D * D);
  phi.leftCols(D) = z;
  for (Index b = 0; b < B; ++b)
    for (Index i = 0; i < D; ++i)
      for (Index j = 0; j < D; ++j) phi(b, D + i * D + j) = z(b, i) * z(b, j);
  return phi;
}

// The attention weights a [B, A + K] (actions first, then charts) and the output [B, out].
// `a` [B, A] and `rw` [B, K] are required when the plan has that context.
template <class T>
struct AttentionResult {
  Mat<T> weights;  // softmax over tokens
  Mat<T> out;      // heads side by side
};

// `basis_scores`, when given, receives G = phi(z) S [B, nb] (the reverse pass needs it).
template <class T>
AttentionResult<T> attend(const AttentionPlan<T>& P, const Mat<T>& z, const Mat<T>* a, const Mat<T>* rw,
                          const Mat<T>* phi_precomputed = nullptr, Mat<T>* basis_scores = nullptr) {
  const Index B = z.rows(), A = P.A, K = P.K, n = A + K;
  Mat<T> G = (phi_precomputed ? *phi_precomputed : query_features(z)) * P.S;  // [B, nb]
  const Vec<T> lz = geom::conformal_factor(z);
  AttentionResult<T> R;
  R.weights.resize(B, n);
  Mat<T> C(B, P.nb());
  for (Index b = 0; b < B; ++b) {
    const T inv_scale = T(1) / (P.sqrt_d / lz(b) + T(1e-8));  // 1 / (tau + 1e-8), tau = sqrt(d) / lambda(z)
    const T lq = lz(b) + T(1e-6);
    // Action tokens sit at z itself, chart tokens at the projected centers.
    for (Index i = 0; i < A; ++i)
      R.weights(b, i) = (lz(b) / lq) * ((*a)(b, i) * G(b, i) + G(b, A + i)) * inv_scale;
    for (Index k = 0; k < K; ++k)
      R.weights(b, A + k) = (P.lambda_chart(k) / lq) * ((*rw)(b, k) * G(b, 2 * A + k)) * inv_scale;
    T m = R.weights(b, 0);
    for (Index j = 1; j < n; ++j)
      if (R.weights(b, j) > m) m = R.weights(b, j);
    T sum = T(0);
    for (Index j = 0; j < n; ++j) {
      using std::exp;
      R.weights(b, j) = exp(R.weights(b, j) - m);
      sum += R.weights(b, j);
    }
    R.weights.row(b) /= sum;
    for (Index i = 0; i < A; ++i) {
      C(b, i) = R.weights(b, i) * (*a)(b, i);
      C(b, A + i) = R.weights(b, i);
    }
    for (Index k = 0; k < K; ++k) C(b, 2 * A + k) = R.weights(b, A + k) * (*rw)(b, k);
  }
  R.out = C * P.O;
  if (basis_scores) *basis_scores = std::move(G);
  return R;
}

}  // namespace cwm::nn
