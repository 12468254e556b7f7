// The continuous-time dynamics (zero temperature, T_c = 0) whose exact solutions the splitting
// schemes approximate, written as first-order ODE right-hand sides for the reference solvers.
//
// With g(z) = lambda(z)^-2 the inverse metric factor, force/control from the Field (field.hpp)
// and F its curl:
//
//   stated       dz/dt = g p
//                dp/dt = -force + u - gamma p + beta g F p
//   hamiltonian  dz/dt = g p
//                dp/dt = -force + u - gamma p + beta g F p - 1/2 |p|^2 grad g
//
// Metrics:
//   poincare  g = ((1 - |z|^2) / 2)^2 exactly (the continuous ideal: none of the reference's
//             clamps or epsilons), grad g = -(1 - |z|^2) z, so the geodesic term is
//             -1/2 |p|^2 grad g = +1/2 (1 - |z|^2) |p|^2 z;
//   flat      g = 1, grad g = 0: both models coincide.
//
// Derivation of the geodesic term's sign: H(z, p) = Phi(z) + 1/2 g(z) |p|^2 gives Hamilton's
// equations dz/dt = dH/dp = g p and dp/dt = -dH/dz = -grad Phi - 1/2 |p|^2 grad g, and
// d/dz (1 - |z|^2)^2 / 4 = -(1 - |z|^2) z. Friction and curl are added to the conservative
// flow; when force = grad Phi and u = 0 the hamiltonian model dissipates
//   dH/dt = grad Phi . g p + g p . (-grad Phi - gamma p + beta g F p) = -gamma g |p|^2,
// because p . F p = 0 for antisymmetric F. So with gamma = 0 it conserves H, curl or not. The
// `stated` model is the design text's equation without the geodesic term; on the Poincare ball
// it does not conserve H.
//
// State: B particles, flattened row-major as [B, 2D], row b = (z_b, p_b).
#pragma once
#include "core/types.hpp"
#include "integrators/fields/field.hpp"

#include <string>

namespace cwm::reference {

enum class ModelKind { stated, hamiltonian };
enum class MetricKind { poincare, flat };

// "stated" / "hamiltonian" and "poincare" / "flat"; anything else throws InputError.
ModelKind parse_model_kind(const std::string& name);
MetricKind parse_metric(const std::string& name);
std::string to_string(ModelKind kind);
std::string to_string(MetricKind metric);

struct ModelParams {
  ModelKind kind = ModelKind::hamiltonian;
  MetricKind metric = MetricKind::poincare;
  double gamma = 0.0;      // friction
  double beta_curl = 1.0;  // coupling of the curl
};

class ContinuousModel {
 public:
  // Keeps a reference to `field`, which must outlive the model.
  ContinuousModel(const Field<double>& field, ModelParams params);

  int dim() const { return field_.dim(); }
  const ModelParams& params() const { return params_; }
  const Field<double>& field() const { return field_; }

  // g(z) = lambda^-2 for one point with |z|^2 = r2, and the factor c with grad g = c z.
  double inv_metric(double r2) const;
  double inv_metric_grad_factor(double r2) const;

  // (dz/dt, dp/dt) at the batch (z, p) [B, D].
  void rhs(const Mat<double>& z, const Mat<double>& p, Mat<double>& dz, Mat<double>& dp) const;
  // The same on the flattened state y [B, 2D] (n = 2 B D numbers), as ODE solvers call it.
  void rhs(const double* y, double* dydt, Index batch) const;

  // H = Phi + 1/2 g |p|^2 per particle [B].
  Vec<double> energy(const Mat<double>& z, const Mat<double>& p) const;

 private:
  const Field<double>& field_;
  ModelParams params_;
};

// [B, D] x [B, D] -> flattened [B, 2D] and back.
Vec<double> pack_state(const Mat<double>& z, const Mat<double>& p);
void unpack_state(const double* y, Index batch, int dim, Mat<double>& z, Mat<double>& p);

}  // namespace cwm::reference
