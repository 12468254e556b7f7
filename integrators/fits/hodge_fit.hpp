// Least-squares Helmholtz-Hodge decomposition of a force field on the ball, solved by Ceres:
//
//   min_theta  (1/N) sum_i |f(z_i) - grad Phi_theta(z_i) - S_theta(z_i)|^2  +  ridge |theta|^2
//
// over the basis of hodge_basis.hpp, at N points uniform in |z| < rho (ball_sampling.hpp). The
// fitted grad Phi is the conservative part, S the solenoidal (divergence-free, tangential) part,
// and the residual h = f - grad Phi - S the harmonic/unexplained part. Each is reported as a
// fraction  |part| / |f|  with |g| = sqrt(mean_i |g(z_i)|^2), the sample estimate of the L^2(ball)
// norm; because the three parts are L^2-orthogonal (hodge_basis.hpp), c^2 + s^2 + r^2 is close to 1
// (exactly 1 only up to sampling error), and the fractions are also reported on an independent
// held-out point set, which is the honest number when the basis is large compared with N.
#pragma once
#include <ceres/types.h>

#include <cstdint>
#include <functional>
#include <string>
#include <utility>

#include "integrators/fields/field.hpp"
#include "integrators/fits/hodge_basis.hpp"

namespace cwm::fits {

// A position-dependent vector field z [B, D] -> f [B, D].
using VectorField = std::function<Mat<double>(const Mat<double>& z)>;

// Which vector of a Field the fit decomposes: the force head `force`, or the full kick `force - control`.
enum class FieldPart { Force, Kick };
FieldPart parse_field_part(const std::string& name);  // "force" | "kick"
std::string field_part_name(FieldPart p);
// The chosen part of `field` (held by reference: it must outlive the returned function).
VectorField field_part(const Field<double>& field, FieldPart part);

struct HodgeFitOptions {
  int phi_degree = 2;
  int curl_degree = 2;
  PotentialBoundary boundary = PotentialBoundary::Dirichlet;
  double radius = 0.9;         // the sampled ball |z| < radius
  Index samples = 2000;        // fit points
  Index holdout = 0;           // held-out points (0: as many as `samples`)
  std::uint64_t seed = 0;
  double ridge = 1e-10;        // Tikhonov weight on |theta|^2 (0: none)
  int threads = 1;
  int max_iterations = 10;     // the problem is linear: Levenberg-Marquardt needs 1-3
  std::string linear_solver = "auto";  // or a Ceres name such as DENSE_QR, DENSE_NORMAL_CHOLESKY
};

struct HodgeFractions {
  double conservative = 0, solenoidal = 0, residual = 0;  // |part| / |f|
  double field_rms = 0;                                     // |f|
  double sum_of_squares() const {
    return conservative * conservative + solenoidal * solenoidal + residual * residual;
  }
};

struct HodgeFitResult {
  explicit HodgeFitResult(HodgeBasis b) : basis(std::move(b)) {}
  HodgeBasis basis;
  Vec<double> phi_coef, curl_coef;
  Mat<double> z, f;            // the fit points and field values
  HodgeFractions fit, holdout; // on the fit points and on the held-out points
  // Cost of the fit.
  Index residuals = 0, parameters = 0, nonzeros_per_row = 0;  // Jacobian size and row sparsity
  std::string linear_solver;   // the Ceres solver used
  int iterations = 0;
  double seconds_total = 0, seconds_jacobian = 0, seconds_linear_solver = 0, seconds_features = 0;
  double initial_cost = 0, final_cost = 0;
  bool converged = false;
  std::string termination;     // Ceres' message
};

// The fractions of a decomposition with coefficients (a, c) of a field f sampled at z.
HodgeFractions hodge_fractions(const HodgeBasis& basis, const Vec<double>& a, const Vec<double>& c,
                               const Mat<double>& z, const Mat<double>& f);

// The linear solver "auto" picks for a Jacobian with `parameters` columns and `nonzeros_per_row`
// structural nonzeros in each row (see hodge_fit.cpp for the reasoning).
ceres::LinearSolverType choose_linear_solver(Index parameters, Index nonzeros_per_row);

// Fits at given points: z, f [N, D]. Fills every field of the result except `holdout`.
HodgeFitResult fit_hodge_samples(const Mat<double>& z, const Mat<double>& f, const HodgeBasis& basis,
                                 const HodgeFitOptions& o);

// Samples `o.samples` points (stream 0 of o.seed) and `o.holdout` held-out ones (stream 1), fits, and
// reports both sets of fractions.
HodgeFitResult fit_hodge(const VectorField& field, int dim, const HodgeFitOptions& o);

}  // namespace cwm::fits
