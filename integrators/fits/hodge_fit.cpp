// The Ceres problem of the Helmholtz-Hodge fit (hodge_fit.hpp).
#include "integrators/fits/hodge_fit.hpp"

#include <ceres/ceres.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/normal_prior.h>

#include <chrono>
#include <cstdlib>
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

// The basis gradients at one sample point, shared by the D residuals of that sample. They do not
// depend on theta, so they are computed once, in double.
struct SampleFeatures {
  std::vector<double> f, gphi, gstream;  // [D], [phi_size x D], [curl_monomials x D]
};

// The stream-function blocks a component d depends on: block m is the pair containing d, with the
// pair's other index and the sign of its contribution (S_i gets +g_j, S_j gets -g_i for pair i < j).
struct CurlTerm {
  int block;  // index into the curl parameter blocks (pair order of upper_triangle)
  int other;
  double sign;
};

// One residual, component d of sample i:
//   (f_d(z_i) - sum_k a_k d_d phi_k(z_i) - sum_{pairs (d, j)} +-sum_k c_{q,k} d_j psi_k(z_i)) / sqrt(N),
// templated on the coefficient scalar for DynamicAutoDiffCostFunction. Its parameter blocks are
// the potential coefficients and only the D - 1 pair blocks containing d: S_d involves no other
// pair, so each Jacobian row has phi_size + (D - 1) K nonzeros out of phi_size + D (D - 1) K / 2.
class ComponentResidual {
 public:
  ComponentResidual(std::shared_ptr<const SampleFeatures> s, int d, int D, Index phi_size, Index stream_size,
                    std::vector<CurlTerm> terms, double scale)
      : s_(std::move(s)), d_(d), D_(D), kp_(phi_size), kc_(stream_size), terms_(std::move(terms)), scale_(scale) {}

  template <class T>
  bool operator()(T const* const* params, T* r) const {
    T acc = T(s_->f[static_cast<size_t>(d_)]);
    size_t block = 0;
    if (kp_ > 0) {
      const T* a = params[block++];
      for (Index k = 0; k < kp_; ++k) acc -= a[k] * s_->gphi[static_cast<size_t>(k * D_ + d_)];
    }
    for (const CurlTerm& t : terms_) {
      const T* c = params[block++];
      T sum = T(0);
      for (Index k = 0; k < kc_; ++k) sum += c[k] * s_->gstream[static_cast<size_t>(k * D_ + t.other)];
      acc -= t.sign * sum;
    }
    r[0] = acc * scale_;
    return true;
  }

 private:
  std::shared_ptr<const SampleFeatures> s_;
  int d_, D_;
  Index kp_, kc_;
  std::vector<CurlTerm> terms_;
  double scale_;
};

// Derivatives per pass of the strided dynamic autodiff: one residual costs O(#its coefficients)
// Jet operations per pass, and there are #coefficients / stride passes.
constexpr int kStride = 8;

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

// Why these solvers. Every residual (sample i, component d) depends on all potential coefficients
// and on the D - 1 stream-function pairs containing d, so the Jacobian has
// nnz = phi_size + (D - 1) K of P = phi_size + D (D - 1) K / 2 entries per row (K stream monomials).
//  - DENSE_QR factors the (augmented) Jacobian itself, so it works with its condition number
//    kappa rather than kappa^2, at 2 M P^2 flops. Monomial bases grow ill-conditioned with the
//    degree, which is reached in low dimension, where P is small: QR whenever P <= 600.
//  - Beyond that, normal equations: DENSE_NORMAL_CHOLESKY forms J^T J in M P^2 flops; with
//    SPARSE_NORMAL_CHOLESKY forming it costs M nnz^2 and the factorisation at most P^3 / 3. In high
//    dimension with a curl part (D = 16, degree 1: nnz = 272 of P = 2057) the sparse product is
//    ~50x cheaper, so SPARSE_NORMAL_CHOLESKY when nnz^2 < P^2 / 4 and a sparse library is built in.
//    The ridge bounds the kappa^2 of the normal equations.
//  - The Schur solvers need eliminable "point" blocks that touch few residuals; here every block
//    touches a fixed fraction of all residuals, so they do not apply.
ceres::LinearSolverType choose_linear_solver(Index parameters, Index nonzeros_per_row) {
  if (parameters <= 600) return ceres::DENSE_QR;
  const bool sparse_available = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
                                ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE);
  if (sparse_available && 4 * nonzeros_per_row * nonzeros_per_row < parameters * parameters)
    return ceres::SPARSE_NORMAL_CHOLESKY;
  return ceres::DENSE_NORMAL_CHOLESKY;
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
  const Index Kp = basis.phi_size(), Kc = basis.curl_monomials();
  std::vector<double*> curl_blocks;  // one block of Kc coefficients per pair, pair-major in curl_coef
  for (Index q = 0; Kc > 0 && q < basis.pairs(); ++q) curl_blocks.push_back(res.curl_coef.data() + q * Kc);
  // For each component d, the pairs that contain it.
  std::vector<std::vector<CurlTerm>> terms(static_cast<size_t>(D));
  {
    int q = 0;
    for (int i = 0; i < D; ++i)
      for (int j = i + 1; j < D; ++j, ++q)
        if (Kc > 0) {
          terms[static_cast<size_t>(i)].push_back({q, j, +1.0});
          terms[static_cast<size_t>(j)].push_back({q, i, -1.0});
        }
  }
  res.nonzeros_per_row = Kp + (Kc > 0 ? Index(D - 1) * Kc : 0);
  const double scale = 1.0 / std::sqrt(double(N));
  for (Index i = 0; i < N; ++i) {
    auto feat = std::make_shared<SampleFeatures>();
    feat->f.assign(f.row(i).data(), f.row(i).data() + D);
    feat->gphi.resize(static_cast<size_t>(Kp * D));
    feat->gstream.resize(static_cast<size_t>(Kc * D));
    const Vec<double> zi = z.row(i).transpose();
    basis.features(zi.data(), feat->gphi.data(), feat->gstream.data());
    for (int d = 0; d < D; ++d) {
      const auto& td = terms[static_cast<size_t>(d)];
      auto* cost = new ceres::DynamicAutoDiffCostFunction<ComponentResidual, kStride>(
          new ComponentResidual(feat, d, int(D), Kp, Kc, td, scale));
      std::vector<double*> blocks;
      if (Kp > 0) blocks.push_back(res.phi_coef.data()), cost->AddParameterBlock(int(Kp));
      for (const CurlTerm& t : td) blocks.push_back(curl_blocks[static_cast<size_t>(t.block)]), cost->AddParameterBlock(int(Kc));
      cost->SetNumResiduals(1);
      problem.AddResidualBlock(cost, nullptr, blocks);
    }
  }
  // The ridge as a Gaussian prior |sqrt(ridge) theta|^2 on each block.
  if (o.ridge > 0) {
    std::vector<std::pair<double*, Index>> all;
    if (Kp > 0) all.emplace_back(res.phi_coef.data(), Kp);
    for (double* c : curl_blocks) all.emplace_back(c, Kc);
    for (const auto& [ptr, n] : all) {
      const ceres::Matrix A = std::sqrt(o.ridge) * ceres::Matrix::Identity(n, n);
      problem.AddResidualBlock(new ceres::NormalPrior(A, ceres::Vector::Zero(n)), nullptr, ptr);
    }
  }
  res.seconds_features = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  ceres::Solver::Options opts;
  if (o.linear_solver == "auto") {
    opts.linear_solver_type = choose_linear_solver(res.parameters, res.nonzeros_per_row);
  } else if (!ceres::StringToLinearSolverType(o.linear_solver, &opts.linear_solver_type)) {
    throw InputError("Hodge fit: unknown Ceres linear solver '" + o.linear_solver + "'");
  }
  opts.minimizer_type = ceres::TRUST_REGION;
  opts.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // The objective is quadratic in theta: with a huge initial trust region the LM damping is
  // negligible and the first step is the Gauss-Newton step, i.e. the least-squares solution.
  opts.initial_trust_region_radius = 1e12;
  opts.max_num_iterations = o.max_iterations;
  // Stopping: Ceres' gradient test is absolute, and after the Gauss-Newton step only rounding is
  // left of the gradient (~1e-12 of its start); an absolute 1e-15 would make LM try and reject
  // rounding-sized steps until max_num_iterations, each one a full factorisation. The gradient
  // scales like mean |f|^2 (coefficients multiply O(1) basis functions), hence this tolerance.
  const double mean_f2 = f.squaredNorm() / double(N);
  opts.function_tolerance = 1e-14;
  opts.gradient_tolerance = 1e-11 * std::max(mean_f2, 1e-300);
  opts.parameter_tolerance = 1e-14;
  opts.num_threads = o.threads;
  // CWM_CERES_PROGRESS=1 prints Ceres' per-iteration log (for diagnosing slow fits).
  opts.minimizer_progress_to_stdout = std::getenv("CWM_CERES_PROGRESS") != nullptr;
  opts.logging_type = opts.minimizer_progress_to_stdout ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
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
