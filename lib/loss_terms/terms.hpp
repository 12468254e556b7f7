// The Phase-2 loss terms over a rollout's outputs (REFERENCE.md 6, design 7), each with its
// reverse-mode derivative. Layouts follow model/rollout.hpp: per-step tensors [B, H*X] with step t
// in columns t*X .. t*X+X-1. Every forward is templated on the scalar (ceres::Jet included); each
// *_vjp takes the cotangent of the scalar loss (`seed`) and accumulates into the given cotangents.
#pragma once
#include <vector>

#include "geometry/poincare.hpp"
#include "geometry/poincare_backward.hpp"

namespace cwm::loss {

// Row-stacks the per-step blocks of a [B, H*X] tensor into [B*H, X] (row b*H + t).
template <class T>
Mat<T> flatten_steps(const Mat<T>& m, Index X) {
  const Index B = m.rows(), H = m.cols() / X;
  Mat<T> out(B * H, X);
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < H; ++t) out.row(b * H + t) = m.block(b, t * X, 1, X);
  return out;
}
template <class T>
Mat<T> unflatten_steps(const Mat<T>& flat, Index B) {
  const Index H = flat.rows() / B, X = flat.cols();
  Mat<T> out(B, H * X);
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < H; ++t) out.block(b, t * X, 1, X) = flat.row(b * H + t);
  return out;
}

// ---- geodesic: mean d(z_pred, z_target) over B x H --------------------------------------------
template <class T>
T geodesic(const Mat<T>& z_pred, const Mat<T>& z_target, Index D) {
  return geom::distance(flatten_steps(z_pred, D), flatten_steps(z_target, D)).mean();
}
template <class T>
void geodesic_vjp(const Mat<T>& z_pred, const Mat<T>& z_target, Index D, T seed, Mat<T>& dz_pred) {
  const Mat<T> zp = flatten_steps(z_pred, D), zt = flatten_steps(z_target, D);
  const Vec<T> dd = Vec<T>::Constant(zp.rows(), seed / T(double(zp.rows())));
  Mat<T> dzp = Mat<T>::Zero(zp.rows(), D);
  geom::distance_vjp<T>(zp, zt, dd, &dzp, nullptr);
  dz_pred += unflatten_steps(dzp, z_pred.rows());
}

// ---- chart cross-entropy: mean over rows of -log softmax(logits)_target ------------------------
// logits [B, H*K]; targets [B*H] in (b, t) order.
template <class T>
T cross_entropy(const Mat<T>& logits, const std::vector<int>& targets, Index K) {
  const Mat<T> L = flatten_steps(logits, K);
  T acc = T(0);
  for (Index r = 0; r < L.rows(); ++r) {
    using std::exp;
    using std::log;
    T m = L(r, 0);
    for (Index k = 1; k < K; ++k)
      if (L(r, k) > m) m = L(r, k);
    T s = T(0);
    for (Index k = 0; k < K; ++k) s += exp(L(r, k) - m);
    acc += m + log(s) - L(r, targets[size_t(r)]);
  }
  return acc / T(double(L.rows()));
}
template <class T>
void cross_entropy_vjp(const Mat<T>& logits, const std::vector<int>& targets, Index K, T seed, Mat<T>& dlogits) {
  const Index B = logits.rows(), H = logits.cols() / K, n = B * H;
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < H; ++t) {
      using std::exp;
      const auto row = logits.block(b, t * K, 1, K);
      const T m = row.maxCoeff();
      RowVec<T> p = (row.array() - m).exp().matrix();
      p /= p.sum();
      p(targets[size_t(b * H + t)]) -= T(1);
      dlogits.block(b, t * K, 1, K) += (seed / T(double(n))) * p;
    }
}
// The fraction of rows whose argmax (first on ties) is the target.
template <class T>
double accuracy(const Mat<T>& logits, const std::vector<int>& targets, Index K) {
  const Mat<T> L = flatten_steps(logits, K);
  Index hits = 0;
  for (Index r = 0; r < L.rows(); ++r) {
    Index best = 0;
    for (Index k = 1; k < K; ++k)
      if (value_of(L(r, k)) > value_of(L(r, best))) best = k;
    hits += best == targets[size_t(r)];
  }
  return double(hits) / double(L.rows());
}

// ---- momentum regularisation: mean of 1/2 g_inv(z) |p|^2 over B x H ---------------------------
template <class T>
T momentum_reg(const Mat<T>& z, const Mat<T>& p, Index D) {
  const Mat<T> zf = flatten_steps(z, D), pf = flatten_steps(p, D);
  const Vec<T> gi = geom::g_inv(zf), p2 = geom::sq_norms(pf);
  return (T(0.5) * gi.array() * p2.array()).mean();
}
template <class T>
void momentum_reg_vjp(const Mat<T>& z, const Mat<T>& p, Index D, T seed, Mat<T>& dz, Mat<T>& dp) {
  const Mat<T> zf = flatten_steps(z, D), pf = flatten_steps(p, D);
  const Index n = zf.rows();
  const Vec<T> gi = geom::g_inv(zf), p2 = geom::sq_norms(pf);
  const T c = seed / T(double(n));
  Mat<T> dzf = Mat<T>::Zero(n, D);
  geom::g_inv_vjp(zf, Vec<T>((T(0.5) * c) * p2), dzf);
  dz += unflatten_steps(dzf, z.rows());
  dp += unflatten_steps(Mat<T>(geom::scale_rows(Vec<T>(c * gi), pf)), p.rows());
}

// ---- energy conservation -----------------------------------------------------------------------
// Unbiased variance over the last axis of E [R, n], averaged over rows: the rollout's sub-step
// energy_var (E = [B*H, N] per-sub-step energies) and the horizon variant (E = [B, H]).
template <class T>
T mean_row_variance(const Mat<T>& E) {
  const Index R = E.rows(), n = E.cols();
  T acc = T(0);
  for (Index r = 0; r < R; ++r) {
    T mean = T(0);
    for (Index s = 0; s < n; ++s) mean += E(r, s);
    mean /= T(double(n));
    T var = T(0);
    for (Index s = 0; s < n; ++s) {
      const T e = E(r, s) - mean;
      var += e * e;
    }
    acc += var / T(double(n - 1));
  }
  return acc / T(double(R));
}
template <class T>
void mean_row_variance_vjp(const Mat<T>& E, T seed, Mat<T>& dE) {
  const Index R = E.rows(), n = E.cols();
  for (Index r = 0; r < R; ++r) {
    const T mean = E.row(r).sum() / T(double(n));
    for (Index s = 0; s < n; ++s) dE(r, s) += seed * T(2) * (E(r, s) - mean) / T(double((n - 1) * R));
  }
}

// Energies H = phi + 1/2 g_inv(z) |p|^2 per row of (z [R, D], p [R, D], phi [R]).
template <class T>
Vec<T> hamiltonian(const Mat<T>& z, const Mat<T>& p, const Vec<T>& phi) {
  const Vec<T> gi = geom::g_inv(z), p2 = geom::sq_norms(p);
  return (phi.array() + T(0.5) * gi.array() * p2.array()).matrix();
}
template <class T>
void hamiltonian_vjp(const Mat<T>& z, const Mat<T>& p, const Vec<T>& dH, Mat<T>& dz, Mat<T>& dp, Vec<T>& dphi) {
  const Vec<T> gi = geom::g_inv(z), p2 = geom::sq_norms(p);
  dphi += dH;
  geom::g_inv_vjp(z, Vec<T>((T(0.5) * dH.array() * p2.array()).matrix()), dz);
  dp += geom::scale_rows(Vec<T>((dH.array() * gi.array()).matrix()), p);
}

// The design's compute_energy_conservation_loss: the variance of H over the horizon steps
// (z, p [B, H*D], phi_eff [B, H]), unbiased, averaged over the batch.
template <class T>
T horizon_energy_variance(const Mat<T>& z, const Mat<T>& p, const Mat<T>& phi_eff, Index D) {
  const Index B = z.rows(), H = z.cols() / D;
  const Mat<T> Ef = hamiltonian(flatten_steps(z, D), flatten_steps(p, D), Vec<T>(flatten_steps(phi_eff, 1).col(0)));
  Mat<T> E(B, H);
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < H; ++t) E(b, t) = Ef(b * H + t, 0);
  return mean_row_variance(E);
}
template <class T>
void horizon_energy_variance_vjp(const Mat<T>& z, const Mat<T>& p, const Mat<T>& phi_eff, Index D, T seed, Mat<T>& dz,
                                 Mat<T>& dp, Mat<T>& dphi_eff) {
  const Index B = z.rows(), H = z.cols() / D;
  const Mat<T> zf = flatten_steps(z, D), pf = flatten_steps(p, D);
  const Vec<T> Ef = hamiltonian(zf, pf, Vec<T>(flatten_steps(phi_eff, 1).col(0)));
  Mat<T> E(B, H), dE = Mat<T>::Zero(B, H);
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < H; ++t) E(b, t) = Ef(b * H + t);
  mean_row_variance_vjp(E, seed, dE);
  Vec<T> dEf(B * H);
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < H; ++t) dEf(b * H + t) = dE(b, t);
  Mat<T> dzf = Mat<T>::Zero(B * H, D), dpf = Mat<T>::Zero(B * H, D);
  Vec<T> dphif = Vec<T>::Zero(B * H);
  hamiltonian_vjp(zf, pf, dEf, dzf, dpf, dphif);
  dz += unflatten_steps(dzf, B);
  dp += unflatten_steps(dpf, B);
  dphi_eff += unflatten_steps(Mat<T>(dphif), B);
}

// ---- Hodge consistency: mean of the harmonic residual's squares --------------------------------
template <class T>
T mean_square(const Mat<T>& x) {
  return x.squaredNorm() / T(double(x.size()));
}
template <class T>
void mean_square_vjp(const Mat<T>& x, T seed, Mat<T>& dx) {
  dx += (T(2) * seed / T(double(x.size()))) * x;
}

}  // namespace cwm::loss
