// The basis of the Helmholtz-Hodge fit  f(z) ~ grad Phi_theta(z) + S_theta(z)  on the ball |z| < rho.
//
// Coordinates x = z / rho (so every basis function is O(1) on the sampled ball), radial weight
// w(x) = 1 - |x|^2 (zero on the sphere |z| = rho), monomials m_k(x) of MonomialSet.
//
// Potential (degree p):
//   Dirichlet (default)  Phi_theta = sum_k a_k w(x) m_k(x),  |a_k| <= p      Phi = 0 on |z| = rho
//   Free                 Phi_theta = sum_k a_k m_k(x),  1 <= deg m_k <= p  (the constant has no gradient)
//
// Divergence-free part (degree q): an antisymmetric matrix of stream functions
//   psi_ij(z) = -psi_ji(z) = sum_k c_{ij,k} w(x) m_k(x)   (i < j, deg m_k <= q),
//   S_i(z) = sum_j d/dz_j psi_ij(z).
// For one coefficient c_{ij,k} with g = grad_z (w m_k) this is S = g_j e_i - g_i e_j.
//
// Why S is divergence-free, for every coefficient vector (not just approximately):
//   div S = sum_i d/dz_i S_i = sum_{i,j} d^2 psi_ij / (dz_i dz_j) = 0,
// because the second derivatives are symmetric in (i, j) while psi_ij is antisymmetric: the
// terms (i, j) and (j, i) cancel pairwise and the diagonal psi_ii is zero.
// Why S is tangential on the sphere |z| = rho: there w = 0 and grad_z w = -2 z / rho^2, so for
// one coefficient g = -2 m_k z / rho^2 and S . z = g_j z_i - g_i z_j = -2 m_k (z_j z_i - z_i z_j) / rho^2 = 0.
//
// Why the residual is the harmonic part: with Phi = 0 on the sphere (Dirichlet) and S . n = 0
// there, the three pieces of f = grad Phi + S + h are orthogonal in L^2(ball):
//   <grad Phi, S> = -<Phi, div S> + boundary integral of Phi S.n = 0,
//   <grad Phi, grad H> = -<Phi, Laplacian H> + boundary integral of Phi dH/dn = 0 for harmonic H,
//   <S, grad H> = -<div S, H> + boundary integral of H S.n = 0.
// As p, q grow the two spans approach grad H^1_0 and the tangential divergence-free fields, and
// the least-squares residual approaches h = grad H, Laplacian H = 0: the part that is both
// curl-free and divergence-free (for example a uniform field, the gradient of a linear H). With
// the Free potential the harmonic gradients are absorbed into grad Phi, and on the ball (simply
// connected, connected boundary) the residual then tends to zero.
#pragma once
#include <string>
#include <vector>

#include "core/types.hpp"
#include "integrators/fits/monomials.hpp"

namespace cwm::fits {

enum class PotentialBoundary { Dirichlet, Free };

std::string boundary_name(PotentialBoundary b);
PotentialBoundary parse_boundary(const std::string& name);  // "dirichlet" | "free"

class HodgeBasis {
 public:
  // phi_degree = -1 drops the potential, curl_degree = -1 the divergence-free part.
  HodgeBasis(int dim, int phi_degree, int curl_degree, double radius,
             PotentialBoundary boundary = PotentialBoundary::Dirichlet);

  int dim() const { return dim_; }
  double radius() const { return rho_; }
  PotentialBoundary boundary() const { return bc_; }
  int phi_degree() const { return phi_.degree(); }
  int curl_degree() const { return curl_.degree(); }
  // Number of potential coefficients a_k.
  Index phi_size() const { return phi_.size() - phi_skip(); }
  // Number of stream monomials per pair (i < j), and of coefficients c_{ij,k} (pairs x monomials).
  Index curl_monomials() const { return curl_.size(); }
  Index pairs() const { return Index(dim_) * (dim_ - 1) / 2; }
  Index curl_size() const { return pairs() * curl_.size(); }
  Index size() const { return phi_size() + curl_size(); }
  // One line: "Phi: dirichlet degree 2 (153 terms); S: degree 1 (120 x 17 = 2040 terms); rho = 0.9".
  std::string describe() const;

  // The potential basis functions phi_k(z) [phi_size()] and the stream functions w m_k [curl_monomials()].
  template <class T>
  void potential_functions(const T* z, T* out) const {
    std::vector<T> x(static_cast<size_t>(dim_)), m(static_cast<size_t>(phi_.size()));
    T w;
    scaled(z, x.data(), w);
    phi_.values(x.data(), m.data());
    for (Index k = 0; k < phi_size(); ++k) out[k] = bc_ == PotentialBoundary::Dirichlet ? w * m[k] : m[k + phi_skip()];
  }
  template <class T>
  void stream_functions(const T* z, T* out) const {
    std::vector<T> x(static_cast<size_t>(dim_));
    T w;
    scaled(z, x.data(), w);
    curl_.values(x.data(), out);
    for (Index k = 0; k < curl_.size(); ++k) out[k] *= w;
  }

  // Closed-form gradients at one point z [D]: gphi [phi_size() x D] = grad_z phi_k,
  // gstream [curl_monomials() x D] = grad_z (w m_k). Row-major.
  template <class T>
  void features(const T* z, T* gphi, T* gstream) const {
    std::vector<T> x(static_cast<size_t>(dim_));
    T w;
    scaled(z, x.data(), w);
    weighted_gradients(phi_, x.data(), w, bc_ == PotentialBoundary::Dirichlet, phi_skip(), gphi);
    weighted_gradients(curl_, x.data(), w, true, 0, gstream);
  }

  // grad Phi_theta and S_theta at one point from its features and the coefficients a [phi_size()],
  // c [curl_size()] (pair-major: c[q * curl_monomials() + k] for pair q in upper_triangle order).
  // Written for a coefficient scalar T (a Jet in the Ceres cost) and feature scalar F.
  template <class T, class F>
  void parts(const F* gphi, const F* gstream, const T* a, const T* c, T* grad, T* sol) const {
    const Index D = dim_, Kc = curl_.size();
    for (Index d = 0; d < D; ++d) grad[d] = sol[d] = T(0);
    for (Index k = 0; k < phi_size(); ++k)
      for (Index d = 0; d < D; ++d) grad[d] += a[k] * gphi[k * D + d];
    Index q = 0;
    for (Index i = 0; i < D; ++i)
      for (Index j = i + 1; j < D; ++j, ++q)
        for (Index k = 0; k < Kc; ++k) {
          const T& ck = c[q * Kc + k];
          sol[i] += ck * gstream[k * D + j];
          sol[j] -= ck * gstream[k * D + i];
        }
  }

  // Batch evaluation of grad Phi_theta and S_theta at z [B, D].
  void evaluate(const Mat<double>& z, const Vec<double>& a, const Vec<double>& c, Mat<double>& grad,
                Mat<double>& sol) const;
  // Phi_theta(z) [B].
  Vec<double> potential(const Mat<double>& z, const Vec<double>& a) const;
  // The divergence of S_theta at z [B] by central differences of step `eps` (a check, not used by the fit).
  Vec<double> numeric_divergence(const Mat<double>& z, const Vec<double>& c, double eps = 1e-5) const;

 private:
  Index phi_skip() const { return bc_ == PotentialBoundary::Free && phi_.size() > 0 ? 1 : 0; }
  template <class T>
  void scaled(const T* z, T* x, T& w) const {
    w = T(1);
    for (int i = 0; i < dim_; ++i) {
      x[i] = z[i] / rho_;
      w -= x[i] * x[i];
    }
  }
  // g[k, :] = grad_z (w m_k) = (-2 x m_k + w dm_k/dx) / rho when weighted, dm_k/dx / rho otherwise;
  // monomials k < skip are left out.
  template <class T>
  void weighted_gradients(const MonomialSet& s, const T* x, const T& w, bool weighted, Index skip, T* g) const {
    const Index K = s.size(), D = dim_;
    if (K == 0) return;
    std::vector<T> m(static_cast<size_t>(K)), dm(static_cast<size_t>(K * D));
    s.values(x, m.data());
    s.gradients(m.data(), dm.data());
    for (Index k = skip; k < K; ++k)
      for (Index i = 0; i < D; ++i) {
        const T dxi = weighted ? T(-2) * x[i] * m[k] + w * dm[k * D + i] : dm[k * D + i];
        g[(k - skip) * D + i] = dxi / rho_;
      }
  }

  int dim_;
  double rho_;
  PotentialBoundary bc_;
  MonomialSet phi_, curl_;
};

}  // namespace cwm::fits
