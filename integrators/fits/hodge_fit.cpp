// The Ceres problem of the Helmholtz-Hodge fit (hodge_fit.hpp).
#include "integrators/fits/hodge_fit.hpp"

#include <ceres/ceres.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/normal_prior.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

#include "integrators/fits/ball_sampling.hpp"

namespace cwm::fits {

FieldPart parse_field_part(const std::string& name) {
  if (name == "force") return FieldPart::Force;
  if (name == "kick") return FieldPart::Kick;
  throw InputError("field part '" + name + "': expected 'force' (the force head) or 'kick' (force - control)");
}
std::string field_part_name(FieldPart p) { return p == FieldPart::Force ? "force" : "kick"; }

VectorField field_part(const Field<double>& field, FieldPart part) {
  return [&field, part](const Mat<double>& z) {
    FieldValues<double> v;
    field.evaluate(z, v);
    if (part == FieldPart::Kick) return Mat<double>(v.force - v.control);
    return v.force;
  };
}

namespace {

double rms(const Mat<double>& m) { return std::sqrt(m.squaredNorm() / double(std::max<Index>(m.rows(), 1))); }

// The residual of one sample, (f(z_i) - grad Phi_theta(z_i) - S_theta(z_i)) / sqrt(N), templated on
// the coefficient scalar for DynamicAutoDiffCostFunction. The basis gradients at z_i do not depend
// on theta, so they are computed once here in double; the Jets only carry d/dtheta, which is exact.
class SampleResidual {
 public:
  SampleResidual(const HodgeBasis& basis, const double* z, const double* f, double scale)
      : basis_(basis),
        f_(f, f + basis.dim()),
        gphi_(static_cast<size_t>(basis.phi_size() * basis.dim())),
        gstream_(static_cast<size_t>(basis.curl_monomials() * basis.dim())),
        scale_(scale) {
    basis.features(z, gphi_.data(), gstream_.data());
  }

  template <class T>
  bool operator()(T const* const* params, T* r) const {
    const bool has_phi = basis_.phi_size() > 0;
    const T* a = has_phi ? params[0] : nullptr;
    const T* c = basis_.curl_size() > 0 ? params[has_phi ? 1 : 0] : nullptr;
    const size_t D = static_cast<size_t>(basis_.dim());
    std::vector<T> g(D), s(D);
    basis_.parts(gphi_.data(), gstream_.data(), a, c, g.data(), s.data());
    for (size_t d = 0; d < D; ++d) r[d] = (T(f_[d]) - g[d] - s[d]) * scale_;
    return true;
  }

 private:
  const HodgeBasis& basis_;
  std::vector<double> f_, gphi_, gstream_;
  double scale_;
};

// Derivatives per pass of the strided dynamic autodiff: the cost of one residual evaluation is
// O(#coefficients) Jet operations whatever the stride, so a wide stride just means fewer passes.
constexpr int kStride = 16;

}  // namespace

HodgeFractions hodge_fractions(const HodgeBasis& basis, const Vec<double>& a, const Vec<double>& c,
                               const Mat<double>& z, const Mat<double>& f) {
  Mat<double> grad, sol;
  basis.evaluate(z, a, c, grad, sol);
  HodgeFractions fr;
  fr.field_rms = rms(f);
  const double den = std::max(fr.field_rms, 1e-300);
  fr.conservative = rms(grad) / den;
  fr.solenoidal = rms(sol) / den;
  fr.residual = rms(Mat<double>(f - grad - sol)) / den;
  return fr;
}

// Why these solvers: every residual depends on every coefficient, so the Jacobian is dense and
// SPARSE_NORMAL_CHOLESKY / the Schur solvers (which need a block structure with eliminable
// "point" blocks) would only add bookkeeping. Of the dense solvers, DENSE_QR factors the augmented
// Jacobian itself and so works with its condition number kappa, while DENSE_NORMAL_CHOLESKY forms
// J^T J (kappa^2) but costs about M P^2 + P^3/3 flops against 2 M P^2 for Householder QR. Monomial
// bases become ill-conditioned as the degree grows, which happens in low dimension (where P is
// small); large P arises in high dimension at low degree, where kappa is moderate and the ridge
// bounds kappa^2 anyway. Hence QR up to a few hundred coefficients, normal equations beyond.
ceres::LinearSolverType choose_linear_solver(Index residuals, Index parameters) {
  (void)residuals;  // both costs are linear in M; only P decides
  return parameters <= 600 ? ceres::DENSE_QR : ceres::DENSE_NORMAL_CHOLESKY;
}

HodgeFitResult fit_hodge_samples(const Mat<double>& z, const Mat<double>& f, const HodgeBasis& basis,
                                 const HodgeFitOptions& o) {
  const Index N = z.rows(), D = basis.dim();
  if (z.cols() != D || f.cols() != D || f.rows() != N)
    throw InputError("Hodge fit: points [" + std::to_string(z.rows()) + ", " + std::to_string(z.cols()) +
                     "] and values [" + std::to_string(f.rows()) + ", " + std::to_string(f.cols()) +
                     "] do not match dimension " + std::to_string(D));
  if (N < 1) throw InputError("Hodge fit: no samples");
  if (!f.allFinite()) throw InputError("Hodge fit: the field is not finite at some sample point");
  if (!(o.ridge >= 0)) throw InputError("Hodge fit: ridge must be >= 0");
  if (o.threads < 1) throw InputError("Hodge fit: threads must be >= 1");

  HodgeFitResult res(basis);
  res.phi_coef = Vec<double>::Zero(basis.phi_size());
  res.curl_coef = Vec<double>::Zero(basis.curl_size());
  res.z = z;
  res.f = f;
  res.residuals = N * D;
  res.parameters = basis.size();

  const auto t0 = std::chrono::steady_clock::now();
  ceres::Problem problem;
  std::vector<double*> blocks;
  std::vector<int> sizes;
  if (basis.phi_size() > 0) blocks.push_back(res.phi_coef.data()), sizes.push_back(int(basis.phi_size()));
  if (basis.curl_size() > 0) blocks.push_back(res.curl_coef.data()), sizes.push_back(int(basis.curl_size()));
  const double scale = 1.0 / std::sqrt(double(N));
  for (Index i = 0; i < N; ++i) {
    const Vec<double> zi = z.row(i).transpose(), fi = f.row(i).transpose();
    auto* cost = new ceres::DynamicAutoDiffCostFunction<SampleResidual, kStride>(
        new SampleResidual(basis, zi.data(), fi.data(), scale));
    for (int s : sizes) cost->AddParameterBlock(s);
    cost->SetNumResiduals(int(D));
    problem.AddResidualBlock(cost, nullptr, blocks);
  }
  // The ridge as a Gaussian prior |sqrt(ridge) theta|^2 on each block.
  if (o.ridge > 0)
    for (size_t k = 0; k < blocks.size(); ++k) {
      const ceres::Matrix A = std::sqrt(o.ridge) * ceres::Matrix::Identity(sizes[k], sizes[k]);
      problem.AddResidualBlock(new ceres::NormalPrior(A, ceres::Vector::Zero(sizes[k])), nullptr, blocks[k]);
    }
  res.seconds_features = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  ceres::Solver::Options opts;
  if (o.linear_solver == "auto") {
    opts.linear_solver_type = choose_linear_solver(res.residuals, res.parameters);
  } else if (!ceres::StringToLinearSolverType(o.linear_solver, &opts.linear_solver_type)) {
    throw InputError("Hodge fit: unknown Ceres linear solver '" + o.linear_solver + "'");
  }
  opts.minimizer_type = ceres::TRUST_REGION;
  opts.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // The objective is quadratic in theta: with a huge initial trust region the LM damping is
  // negligible and the first step is the Gauss-Newton step, i.e. the least-squares solution.
  opts.initial_trust_region_radius = 1e12;
  opts.max_num_iterations = o.max_iterations;
  opts.function_tolerance = 1e-15;
  opts.gradient_tolerance = 1e-15;
  opts.parameter_tolerance = 1e-14;
  opts.num_threads = o.threads;
  opts.logging_type = ceres::SILENT;
  opts.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(opts, &problem, &summary);

  res.linear_solver = ceres::LinearSolverTypeToString(summary.linear_solver_type_used);
  res.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  res.seconds_total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.seconds_jacobian = summary.jacobian_evaluation_time_in_seconds;
  res.seconds_linear_solver = summary.linear_solver_time_in_seconds;
  res.initial_cost = summary.initial_cost;
  res.final_cost = summary.final_cost;
  res.converged = summary.termination_type == ceres::CONVERGENCE;
  res.termination = summary.message;
  if (!summary.IsSolutionUsable())
    throw std::runtime_error("Hodge fit: Ceres returned no usable solution: " + summary.message);
  res.fit = hodge_fractions(basis, res.phi_coef, res.curl_coef, z, f);
  return res;
}

HodgeFitResult fit_hodge(const VectorField& field, int dim, const HodgeFitOptions& o) {
  if (o.samples < 1) throw InputError("Hodge fit: --samples must be >= 1");
  if (o.holdout < 0) throw InputError("Hodge fit: the held-out sample count must be >= 0");
  const HodgeBasis basis(dim, o.phi_degree, o.curl_degree, o.radius, o.boundary);
  const Mat<double> z = sample_ball(o.samples, dim, o.radius, o.seed, 0);
  const Mat<double> f = field(z);
  HodgeFitResult res = fit_hodge_samples(z, f, basis, o);
  const Mat<double> zh = sample_ball(o.holdout > 0 ? o.holdout : o.samples, dim, o.radius, o.seed, 1);
  const Mat<double> fh = field(zh);
  if (!fh.allFinite()) throw InputError("Hodge fit: the field is not finite at some held-out point");
  res.holdout = hodge_fractions(basis, res.phi_coef, res.curl_coef, zh, fh);
  return res;
}

}  // namespace cwm::fits
