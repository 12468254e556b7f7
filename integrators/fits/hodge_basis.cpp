// Batch evaluation and description of the Hodge basis (hodge_basis.hpp).
#include "integrators/fits/hodge_basis.hpp"

#include <cmath>

namespace cwm::fits {

std::string boundary_name(PotentialBoundary b) { return b == PotentialBoundary::Dirichlet ? "dirichlet" : "free"; }

PotentialBoundary parse_boundary(const std::string& name) {
  if (name == "dirichlet") return PotentialBoundary::Dirichlet;
  if (name == "free") return PotentialBoundary::Free;
  throw InputError("potential boundary '" + name + "': expected 'dirichlet' or 'free'");
}

HodgeBasis::HodgeBasis(int dim, int phi_degree, int curl_degree, double radius, PotentialBoundary boundary)
    : dim_(dim), rho_(radius), bc_(boundary), phi_(dim, phi_degree), curl_(dim, curl_degree) {
  if (!(radius > 0) || !(radius < 1))
    throw InputError("Hodge basis: the sampling radius must lie in (0, 1), got " + std::to_string(radius));
  if (dim < 2 && curl_degree >= 0)
    throw InputError("Hodge basis: a divergence-free part needs dimension >= 2 (use curl degree -1 in 1-D)");
  if (size() == 0) throw InputError("Hodge basis: both parts are empty (potential and curl degree give no terms)");
}

std::string HodgeBasis::describe() const {
  std::string s = "Phi: ";
  s += phi_degree() < 0 ? std::string("none") : boundary_name(bc_) + " degree " + std::to_string(phi_degree());
  s += " (" + std::to_string(phi_size()) + " terms); S: ";
  s += curl_degree() < 0 ? std::string("none") : "degree " + std::to_string(curl_degree());
  s += " (" + std::to_string(pairs()) + " x " + std::to_string(curl_monomials()) + " = " + std::to_string(curl_size()) +
       " terms); rho = " + std::to_string(rho_);
  return s;
}

void HodgeBasis::evaluate(const Mat<double>& z, const Vec<double>& a, const Vec<double>& c, Mat<double>& grad,
                          Mat<double>& sol) const {
  if (z.cols() != dim_ || a.size() != phi_size() || c.size() != curl_size())
    throw InputError("Hodge basis: points or coefficients do not match the basis");
  grad.resize(z.rows(), dim_);
  sol.resize(z.rows(), dim_);
  std::vector<double> gp(static_cast<size_t>(phi_size() * dim_)), gs(static_cast<size_t>(curl_monomials() * dim_)), zb(static_cast<size_t>(dim_));
  std::vector<double> g(static_cast<size_t>(dim_)), s(static_cast<size_t>(dim_));
  for (Index b = 0; b < z.rows(); ++b) {
    for (int i = 0; i < dim_; ++i) zb[static_cast<size_t>(i)] = z(b, i);
    features(zb.data(), gp.data(), gs.data());
    parts(gp.data(), gs.data(), a.data(), c.data(), g.data(), s.data());
    for (int i = 0; i < dim_; ++i) grad(b, i) = g[static_cast<size_t>(i)], sol(b, i) = s[static_cast<size_t>(i)];
  }
}

Vec<double> HodgeBasis::potential(const Mat<double>& z, const Vec<double>& a) const {
  if (z.cols() != dim_ || a.size() != phi_size()) throw InputError("Hodge basis: points or coefficients do not match");
  Vec<double> out(z.rows());
  std::vector<double> f(static_cast<size_t>(phi_size())), zb(static_cast<size_t>(dim_));
  for (Index b = 0; b < z.rows(); ++b) {
    for (int i = 0; i < dim_; ++i) zb[static_cast<size_t>(i)] = z(b, i);
    potential_functions(zb.data(), f.data());
    double v = 0;
    for (Index k = 0; k < phi_size(); ++k) v += a(k) * f[static_cast<size_t>(k)];
    out(b) = v;
  }
  return out;
}

Vec<double> HodgeBasis::numeric_divergence(const Mat<double>& z, const Vec<double>& c, double eps) const {
  const Vec<double> a0 = Vec<double>::Zero(phi_size());
  Vec<double> div = Vec<double>::Zero(z.rows());
  Mat<double> g, sp, sm;
  for (int i = 0; i < dim_; ++i) {
    Mat<double> zp = z, zm = z;
    zp.col(i).array() += eps;
    zm.col(i).array() -= eps;
    evaluate(zp, a0, c, g, sp);
    evaluate(zm, a0, c, g, sm);
    div += (sp.col(i) - sm.col(i)) / (2 * eps);
  }
  return div;
}

}  // namespace cwm::fits
