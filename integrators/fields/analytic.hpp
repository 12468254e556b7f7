// Closed-form force fields: the test problems on which integrators are compared with reference
// ODE solutions, and the analytic part of the world model's potential.
//
// Every field here satisfies the convention of field.hpp exactly: force = grad Phi, control = 0,
// so the momentum equation reads  dp/dt = -grad Phi - gamma p + beta lambda^-2 F p.
//
//   harmonic          Phi = 1/2 omega^2 |z|^2                     force = omega^2 z
//   hyperbolic-drive  Phi = alpha U,  U = -2 atanh(r)             force = -2 alpha z / (r (1 - r^2))
//   double-well       Phi = a (z_0^2 - b^2)^2                     force = 4 a z_0 (z_0^2 - b^2) e_0
//   rank2-curl        Phi = 0, F = s (e_i e_j^T - e_j e_i^T)      (one rotation plane)
//   multiplane-curl   Phi = 0, F = sum_k (s/k) (e_{2k-2} e_{2k-1}^T - e_{2k-1} e_{2k-2}^T), k = 1..planes
//
// The hyperbolic drive uses the reference's r = clamp(|z|, 1e-6, 1 - 1e-6) (REFERENCE.md 3). The
// clamp is there only so that the formulas never divide by zero: at the origin the direction
// z / |z| of the force is undefined (the force has magnitude 2 alpha there but no limit), and at
// the boundary atanh and 1 / (1 - r^2) diverge. Away from those two sets force = grad Phi exactly.
//
// The fields are templates on the scalar T (double, float, ceres::Jet). Parameters are plain
// doubles: they are constants of the problem, never differentiated.
#pragma once
#include "core/scalar.hpp"
#include "core/types.hpp"
#include "integrators/fields/field.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cwm::fields {

// Shortest round-trip decimal form of a parameter, for canonical field names ("harmonic:omega=2").
inline std::string format_param(double x) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), x);
  return std::string(buf.data(), res.ptr);
}

// Throws when a batch of points does not have the field's dimension.
template <class T>
void check_field_input(const Field<T>& f, Index cols) {
  if (cols != f.dim())
    throw InputError(f.name() + ": points have " + std::to_string(cols) + " columns, the field's dimension is " +
                     std::to_string(f.dim()));
}

// A field with a closed-form potential. evaluate() is assembled from potential() and
// gradient(), so force == gradient() by construction; tests compare gradient() with central
// differences (or Jet derivatives) of potential() to check the closed forms themselves.
template <class T>
class AnalyticField : public Field<T> {
 public:
  explicit AnalyticField(int dim) : dim_(dim) {
    if (dim < 1) throw InputError("field dimension must be >= 1, got " + std::to_string(dim));
  }
  int dim() const override { return dim_; }

  // Phi(z) [B, 1].
  virtual Mat<T> potential(const Mat<T>& z) const = 0;
  // grad Phi(z) [B, D], in closed form.
  virtual Mat<T> gradient(const Mat<T>& z) const = 0;

  void evaluate(const Mat<T>& z, FieldValues<T>& out) const override {
    evaluate_forces(z, out);
    out.phi = potential(z);
  }
  void evaluate_forces(const Mat<T>& z, FieldValues<T>& out) const override {
    check_field_input(*this, z.cols());
    out.force = gradient(z);
    out.control.setZero(z.rows(), dim_);
  }
  bool has_curl() const override { return false; }
  void curl(const Mat<T>& z, Mat<T>& F) const override { F = Mat<T>::Zero(z.rows(), Index(dim_) * dim_); }

 private:
  int dim_;
};

// Phi = 1/2 omega^2 |z|^2, force = omega^2 z.
template <class T>
class HarmonicField final : public AnalyticField<T> {
 public:
  HarmonicField(int dim, double omega = 1.0) : AnalyticField<T>(dim), omega_(omega) {}
  Mat<T> potential(const Mat<T>& z) const override {
    return (T(0.5 * omega_ * omega_) * z.rowwise().squaredNorm()).eval();
  }
  Mat<T> gradient(const Mat<T>& z) const override { return (T(omega_ * omega_) * z).eval(); }
  std::string name() const override { return "harmonic:omega=" + format_param(omega_); }
  double omega() const { return omega_; }

 private:
  double omega_;
};

// The design's analytic hyperbolic drive, Phi = alpha U with U = -2 atanh(r),
// force = alpha dU/dz = -2 alpha z / (r (1 - r^2)), r = clamp(|z|, 1e-6, 1 - 1e-6).
// With the reference's sign convention the kick -force points *away* from the centre
// (REFERENCE.md 7.8); Phi decreases outward.
template <class T>
class HyperbolicDriveField final : public AnalyticField<T> {
 public:
  static constexpr double kRadiusMin = 1e-6;      // only to avoid 0/0 at the origin
  static constexpr double kRadiusMax = 1 - 1e-6;  // only to keep atanh and 1/(1-r^2) finite

  HyperbolicDriveField(int dim, double alpha = 0.5) : AnalyticField<T>(dim), alpha_(alpha) {}
  Mat<T> potential(const Mat<T>& z) const override {
    Mat<T> phi(z.rows(), 1);
    for (Index b = 0; b < z.rows(); ++b) phi(b, 0) = T(alpha_) * T(-2) * atanh_(radius(z, b));
    return phi;
  }
  Mat<T> gradient(const Mat<T>& z) const override {
    Mat<T> g(z.rows(), z.cols());
    for (Index b = 0; b < z.rows(); ++b) {
      const T r = radius(z, b);
      g.row(b) = (T(-2 * alpha_) / (r * (T(1) - r * r))) * z.row(b);
    }
    return g;
  }
  std::string name() const override { return "hyperbolic-drive:alpha=" + format_param(alpha_); }
  double alpha() const { return alpha_; }

 private:
  static T radius(const Mat<T>& z, Index b) {
    using std::sqrt;
    return clamp(T(sqrt(T(z.row(b).squaredNorm()))), kRadiusMin, kRadiusMax);
  }
  double alpha_;
};

// A quartic double well along axis 0: Phi = a (z_0^2 - b^2)^2, minima at z_0 = +-b.
template <class T>
class DoubleWellField final : public AnalyticField<T> {
 public:
  DoubleWellField(int dim, double a = 1.0, double b = 0.5) : AnalyticField<T>(dim), a_(a), b_(b) {}
  Mat<T> potential(const Mat<T>& z) const override {
    Mat<T> phi(z.rows(), 1);
    for (Index k = 0; k < z.rows(); ++k) {
      const T w = z(k, 0) * z(k, 0) - T(b_ * b_);
      phi(k, 0) = T(a_) * w * w;
    }
    return phi;
  }
  Mat<T> gradient(const Mat<T>& z) const override {
    Mat<T> g = Mat<T>::Zero(z.rows(), z.cols());
    for (Index k = 0; k < z.rows(); ++k) g(k, 0) = T(4 * a_) * z(k, 0) * (z(k, 0) * z(k, 0) - T(b_ * b_));
    return g;
  }
  std::string name() const override { return "double-well:a=" + format_param(a_) + ",b=" + format_param(b_); }

 private:
  double a_, b_;
};

// Whether no axis appears in two planes (then the planes' rotations commute and act
// independently, and Field::curl_planes() may return them).
inline bool planes_are_disjoint(const std::vector<CurlPlane>& planes) {
  std::vector<int> axes;
  for (const CurlPlane& pl : planes) axes.push_back(pl.i), axes.push_back(pl.j);
  std::sort(axes.begin(), axes.end());
  return std::adjacent_find(axes.begin(), axes.end()) == axes.end();
}

// A constant antisymmetric curl F = sum_planes s (e_i e_j^T - e_j e_i^T), with Phi = 0 and no
// force. The planes need not be disjoint, but the named fields below use disjoint ones, which
// is when the rotation exp(h T) is a product of independent plane rotations; then curl_planes()
// hands them to the rotation sub-step.
template <class T>
class ConstantCurlField final : public AnalyticField<T> {
 public:
  ConstantCurlField(int dim, std::vector<CurlPlane> planes, std::string name)
      : AnalyticField<T>(dim), planes_(std::move(planes)), name_(std::move(name)), F_(Mat<T>::Zero(dim, dim)) {
    for (const CurlPlane& pl : planes_) {
      if (pl.i < 0 || pl.j < 0 || pl.i >= dim || pl.j >= dim || pl.i == pl.j)
        throw InputError(name_ + ": plane (" + std::to_string(pl.i) + "," + std::to_string(pl.j) +
                         ") needs two distinct axes in [0, " + std::to_string(dim) + ")");
      F_(pl.i, pl.j) += T(pl.strength);
      F_(pl.j, pl.i) -= T(pl.strength);
    }
    disjoint_ = planes_are_disjoint(planes_);
  }
  Mat<T> potential(const Mat<T>& z) const override { return Mat<T>::Zero(z.rows(), 1); }
  Mat<T> gradient(const Mat<T>& z) const override { return Mat<T>::Zero(z.rows(), z.cols()); }
  bool has_curl() const override { return true; }
  void curl(const Mat<T>& z, Mat<T>& F) const override {
    const Index d = this->dim();
    F.resize(z.rows(), d * d);
    for (Index b = 0; b < z.rows(); ++b) F.row(b) = Eigen::Map<const RowVec<T>>(F_.data(), d * d);
  }
  const std::vector<CurlPlane>* curl_planes() const override { return disjoint_ ? &planes_ : nullptr; }
  std::string name() const override { return name_; }
  const std::vector<CurlPlane>& planes() const { return planes_; }
  // The constant D x D curl matrix.
  const Mat<T>& matrix() const { return F_; }

 private:
  std::vector<CurlPlane> planes_;
  std::string name_;
  Mat<T> F_;
  bool disjoint_ = false;
};

// rank2-curl: F = s (e_i e_j^T - e_j e_i^T).
template <class T>
std::unique_ptr<ConstantCurlField<T>> make_rank2_curl(int dim, double s = 1.0, int i = 0, int j = 1) {
  return std::make_unique<ConstantCurlField<T>>(
      dim, std::vector<CurlPlane>{{i, j, s}},
      "rank2-curl:s=" + format_param(s) + ",i=" + std::to_string(i) + ",j=" + std::to_string(j));
}

// multiplane-curl: planes (0,1), (2,3), ... with strengths s, s/2, s/3, ...; `planes` defaults
// to min(3, D/2). With more than one plane the curl has rank > 2, which is where the classic
// Boris rotation stops being the exact rotation exp(h T) (REFERENCE.md 7.1).
inline int default_curl_planes(int dim) { return std::min(3, dim / 2); }

template <class T>
std::unique_ptr<ConstantCurlField<T>> make_multiplane_curl(int dim, double s = 1.0, int planes = -1) {
  if (planes < 0) planes = default_curl_planes(dim);
  if (planes < 1 || planes > dim / 2)  // not 2 * planes > dim: that overflows for planes near INT_MAX
    throw InputError("multiplane-curl: planes=" + std::to_string(planes) + " needs 1 <= planes <= D/2 = " +
                     std::to_string(dim / 2));
  std::vector<CurlPlane> pl;
  for (int k = 0; k < planes; ++k) pl.push_back({2 * k, 2 * k + 1, s / double(k + 1)});
  return std::make_unique<ConstantCurlField<T>>(
      dim, std::move(pl), "multiplane-curl:s=" + format_param(s) + ",planes=" + std::to_string(planes));
}

// The sum of fields: force, control and phi add, curls add, has_curl is true if any term has one.
// Works for any Field<T>, the learned one included.
template <class T>
class SumField final : public Field<T> {
 public:
  explicit SumField(std::vector<std::unique_ptr<Field<T>>> terms) : terms_(std::move(terms)) {
    if (terms_.empty()) throw InputError("a sum of fields needs at least one term");
    for (const auto& t : terms_)
      if (t->dim() != terms_.front()->dim())
        throw InputError("sum of fields: '" + t->name() + "' has dimension " + std::to_string(t->dim()) +
                         ", '" + terms_.front()->name() + "' has " + std::to_string(terms_.front()->dim()));
    // The sum's curl is in plane form when every curl term's is and the union stays disjoint.
    std::vector<CurlPlane> all;
    bool planar = true;
    for (const auto& t : terms_) {
      if (!t->has_curl()) continue;
      const std::vector<CurlPlane>* pl = t->curl_planes();
      if (!pl) {
        planar = false;
        break;
      }
      all.insert(all.end(), pl->begin(), pl->end());
    }
    if (planar && !all.empty() && planes_are_disjoint(all)) planes_ = std::move(all);
  }
  int dim() const override { return terms_.front()->dim(); }
  void evaluate(const Mat<T>& z, FieldValues<T>& out) const override { add_terms(z, out, true); }
  void evaluate_forces(const Mat<T>& z, FieldValues<T>& out) const override { add_terms(z, out, false); }
  bool has_curl() const override {
    for (const auto& t : terms_)
      if (t->has_curl()) return true;
    return false;
  }
  void curl(const Mat<T>& z, Mat<T>& F) const override {
    F = Mat<T>::Zero(z.rows(), Index(dim()) * dim());
    Mat<T> part;
    for (const auto& t : terms_) {
      if (!t->has_curl()) continue;
      t->curl(z, part);
      F += part;
    }
  }
  const std::vector<CurlPlane>* curl_planes() const override { return planes_ ? &*planes_ : nullptr; }

  std::string name() const override {
    std::string n;
    for (const auto& t : terms_) {
      if (!n.empty()) n += '+';
      n += t->name();
    }
    return n;
  }
  const std::vector<std::unique_ptr<Field<T>>>& terms() const { return terms_; }

 private:
  // The terms' values summed in order: evaluate() with phi, evaluate_forces() without.
  void add_terms(const Mat<T>& z, FieldValues<T>& out, bool with_phi) const {
    auto eval = [&](const Field<T>& f, FieldValues<T>& v) { with_phi ? f.evaluate(z, v) : f.evaluate_forces(z, v); };
    eval(*terms_.front(), out);
    FieldValues<T> part;
    for (size_t k = 1; k < terms_.size(); ++k) {
      eval(*terms_[k], part);
      out.force += part.force;
      out.control += part.control;
      if (with_phi) out.phi += part.phi;
    }
  }

  std::vector<std::unique_ptr<Field<T>>> terms_;
  std::optional<std::vector<CurlPlane>> planes_;
};

}  // namespace cwm::fields
