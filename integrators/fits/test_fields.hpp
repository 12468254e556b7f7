// Force fields with a known Helmholtz-Hodge decomposition, to validate the fits. The analytic
// fields of integrators/fields/analytic.hpp are all conservative as position fields (their curls
// act on momenta, not through `force`), so the divergence-free and harmonic test cases live here:
//
//   rotation-force:s,i,j   force = s A z, A = e_i e_j^T - e_j e_i^T         divergence-free, linear,
//                          tangential to every sphere: exactly in the S basis at curl degree 0
//   vortex-force:s,i,j     force = s A z / (1 - |z|^2)                        divergence-free, tangential,
//                          not polynomial: approached as the curl degree grows
//   uniform-force:c,k      Phi = c z_k, force = c e_k                          curl-free and divergence-free:
//                          the harmonic part of the Dirichlet decomposition, a gradient for the free one
//
// div(g(|z|^2) A z) = 2 g' z^T A z + g tr A = 0 for every antisymmetric A, which covers the first two.
// They have no potential, so their phi is 0 (the integrators' energy then counts only kinetic energy).
// register_test_fields<T>() adds the three names to the field-spec registry (once; later calls do nothing).
#pragma once
#include <mutex>

#include "core/scalar.hpp"
#include "integrators/fields/analytic.hpp"
#include "integrators/fields/field_spec.hpp"

namespace cwm::fits {

// force = s g(z) (z_j e_i - z_i e_j), with g = 1 (rotation) or 1 / max(1 - |z|^2, 1e-6) (vortex;
// the floor only keeps points on or outside the unit sphere finite).
template <class T>
class PlaneRotationForce final : public Field<T> {
 public:
  PlaneRotationForce(int dim, double s, int i, int j, bool vortex) : dim_(dim), s_(s), i_(i), j_(j), vortex_(vortex) {
    if (dim < 2 || i < 0 || j < 0 || i >= dim || j >= dim || i == j)
      throw InputError(std::string(vortex ? "vortex-force" : "rotation-force") + ": plane (" + std::to_string(i) + "," +
                       std::to_string(j) + ") needs two distinct axes in [0, " + std::to_string(dim) + ")");
  }
  int dim() const override { return dim_; }
  void evaluate(const Mat<T>& z, FieldValues<T>& out) const override {
    fields::check_field_input(*this, z.cols());
    out.force = Mat<T>::Zero(z.rows(), dim_);
    for (Index b = 0; b < z.rows(); ++b) {
      T g = T(s_);
      if (vortex_) g /= clamp_min(T(T(1) - z.row(b).squaredNorm()), 1e-6);
      out.force(b, i_) = g * z(b, j_);
      out.force(b, j_) = -g * z(b, i_);
    }
    out.control = Mat<T>::Zero(z.rows(), dim_);
    out.phi = Mat<T>::Zero(z.rows(), 1);
  }
  bool has_curl() const override { return false; }
  void curl(const Mat<T>& z, Mat<T>& F) const override { F = Mat<T>::Zero(z.rows(), Index(dim_) * dim_); }
  std::string name() const override {
    return std::string(vortex_ ? "vortex-force" : "rotation-force") + ":s=" + fields::format_param(s_) +
           ",i=" + std::to_string(i_) + ",j=" + std::to_string(j_);
  }

 private:
  int dim_;
  double s_;
  int i_, j_;
  bool vortex_;
};

// Phi = c z_k, force = c e_k.
template <class T>
class UniformForce final : public fields::AnalyticField<T> {
 public:
  UniformForce(int dim, double c, int k) : fields::AnalyticField<T>(dim), c_(c), k_(k) {
    if (k < 0 || k >= dim)
      throw InputError("uniform-force: axis k=" + std::to_string(k) + " outside [0, " + std::to_string(dim) + ")");
  }
  Mat<T> potential(const Mat<T>& z) const override { return (T(c_) * z.col(k_)).eval(); }
  Mat<T> gradient(const Mat<T>& z) const override {
    Mat<T> g = Mat<T>::Zero(z.rows(), z.cols());
    g.col(k_).setConstant(T(c_));
    return g;
  }
  std::string name() const override { return "uniform-force:c=" + fields::format_param(c_) + ",k=" + std::to_string(k_); }

 private:
  double c_;
  int k_;
};

template <class T>
void register_test_fields_once() {
  using fields::FieldParams;
  auto& r = fields::field_registry<T>();
  if (r.count("rotation-force")) return;
  fields::register_field<T>("rotation-force", [](FieldParams& p, int d) -> std::unique_ptr<Field<T>> {
    const double s = p.number("s", 1.0);
    const int i = p.integer("i", 0);
    return std::make_unique<PlaneRotationForce<T>>(d, s, i, p.integer("j", 1), false);
  });
  fields::register_field<T>("vortex-force", [](FieldParams& p, int d) -> std::unique_ptr<Field<T>> {
    const double s = p.number("s", 1.0);
    const int i = p.integer("i", 0);
    return std::make_unique<PlaneRotationForce<T>>(d, s, i, p.integer("j", 1), true);
  });
  fields::register_field<T>("uniform-force", [](FieldParams& p, int d) -> std::unique_ptr<Field<T>> {
    const double c = p.number("c", 1.0);
    return std::make_unique<UniformForce<T>>(d, c, p.integer("k", 0));
  });
}

// Idempotent and safe to call from several threads at once: the studies' sweeps make Hodge
// targets (make_hodge_target) on worker threads, and two first calls racing on the registry
// registered "rotation-force" twice. Once per scalar type; a caller that registered them already
// (by name) is left alone.
template <class T>
void register_test_fields() {
  static std::once_flag once;
  std::call_once(once, [] { register_test_fields_once<T>(); });
}

}  // namespace cwm::fits
