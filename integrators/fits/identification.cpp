// The Ceres fit of rollouts to trajectories (identification.hpp).
#include "integrators/fits/identification.hpp"

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "integrators/fits/identification_model.hpp"

namespace cwm::fits {
namespace {

constexpr int kStride = kNumParams;  // one forward-mode pass carries all four derivatives
using Jet = ceres::Jet<double, kStride>;

// All positions of all particles at all steps, (model - observed) / sqrt(S B D).
class RolloutResidual {
 public:
  RolloutResidual(const Trajectories& data, IdentificationScheme scheme)
      : data_(data),
        scheme_(std::move(scheme)),
        known_d_(make_known_field<double>(data.setup.field, data.setup.dim)),
        known_j_(make_known_field<Jet>(data.setup.field, data.setup.dim)),
        scale_(1.0 / std::sqrt(double(count()))) {}

  Index count() const { return Index(data_.setup.steps) * data_.setup.particles * data_.setup.dim; }

  template <class T>
  bool operator()(T const* const* params, T* r) const {
    const T theta[kNumParams] = {params[0][0], params[1][0], params[2][0], params[3][0]};
    const Field<T>* known = nullptr;
    if constexpr (std::is_same_v<T, double>) known = known_d_.get();
    else known = known_j_.get();
    const std::vector<Mat<T>> z =
        rollout_positions<T>(scheme_, known, data_.setup.dim, theta, data_.z0, data_.p0, data_.setup.steps);
    Index k = 0;
    for (size_t t = 0; t < z.size(); ++t)
      for (Index b = 0; b < z[t].rows(); ++b)
        for (Index d = 0; d < z[t].cols(); ++d) r[k++] = (z[t](b, d) - T(data_.z[t](b, d))) * scale_;
    return true;
  }

 private:
  const Trajectories& data_;
  IdentificationScheme scheme_;
  std::unique_ptr<Field<double>> known_d_;
  std::unique_ptr<Field<Jet>> known_j_;
  double scale_;
};

bool contains(const std::vector<ParamId>& v, ParamId id) { return std::find(v.begin(), v.end(), id) != v.end(); }

}  // namespace

PhysicalParams default_start_values() {
  PhysicalParams p;
  p[ParamId::Gamma] = 0.5;
  p[ParamId::Alpha] = 0.2;
  p[ParamId::BetaCurl] = 0.5;
  p[ParamId::KickWeight] = 1.0;  // the consistent scheme's value
  return p;
}

IdentifyResult identify(const Trajectories& data, const IdentifyOptions& o) {
  if (o.fit.empty()) throw InputError("identify: no parameter to fit");
  if (data.z.size() != size_t(data.setup.steps)) throw InputError("identify: the data hold no observations");
  const IdentificationScheme scheme = make_identification_scheme(o.scheme.empty() ? data.setup.scheme : o.scheme,
                                                                 data.setup.dt);
  IdentifyResult res;
  res.fitted = o.fit;
  res.truth = data.truth;
  res.scheme = scheme.name;
  // Start values: given ones, else defaults for fitted parameters; parameters held fixed default
  // to the data's truth (and the kick weight to the model scheme as written).
  const PhysicalParams defaults = default_start_values();
  for (ParamId id : kAllParams) {
    if (contains(o.start_given, id)) res.start[id] = o.start[id];
    else if (contains(o.fit, id)) res.start[id] = defaults[id];
    else res.start[id] = id == ParamId::KickWeight ? scheme.kick_total : data.truth[id];
  }
  res.estimate = res.start;

  const auto t0 = std::chrono::steady_clock::now();
  auto* functor = new RolloutResidual(data, scheme);
  const Index n = functor->count();
  auto* cost = new ceres::DynamicAutoDiffCostFunction<RolloutResidual, kStride>(functor);
  for (int k = 0; k < kNumParams; ++k) cost->AddParameterBlock(1);
  cost->SetNumResiduals(int(n));
  ceres::Problem problem;
  std::vector<double*> blocks;
  for (double& x : res.estimate.v) blocks.push_back(&x);
  problem.AddResidualBlock(cost, nullptr, blocks);
  for (ParamId id : kAllParams)
    if (!contains(o.fit, id)) problem.SetParameterBlockConstant(&res.estimate[id]);

  ceres::Solver::Options opts;
  opts.linear_solver_type = ceres::DENSE_QR;
  opts.max_num_iterations = o.max_iterations;
  opts.function_tolerance = 1e-16;
  opts.gradient_tolerance = 1e-18;
  opts.parameter_tolerance = 1e-14;
  opts.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(opts, &problem, &summary);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.initial_cost = summary.initial_cost;
  res.final_cost = summary.final_cost;
  res.rms_position_error = std::sqrt(2 * summary.final_cost);
  res.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  res.converged = summary.termination_type == ceres::CONVERGENCE;
  res.termination = summary.message;
  if (!summary.IsSolutionUsable()) throw std::runtime_error("identify: Ceres returned no usable solution: " + summary.message);

  res.std_error.fill(std::numeric_limits<double>::quiet_NaN());
  ceres::Covariance::Options copts;
  // SPARSE_QR (SuiteSparseQR) reports a rank-deficient Jacobian by failing. DENSE_SVD would too,
  // but it runs Eigen's BDCSVD/JacobiSVD inside the statically linked, SSE2-built Ceres, whose
  // instantiations collide (ODR) with the project's AVX2-built ones of the same Eigen types
  // (lib/data/teacher.cpp uses JacobiSVD<Mat<double>>): mixed 16/32-byte aligned allocation,
  // heap corruption in `cwm`. See the report of issue 6.
  copts.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance cov(copts);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (ParamId id : o.fit) pairs.emplace_back(&res.estimate[id], &res.estimate[id]);
  {
    // A rank-deficient Jacobian is an expected outcome here (reported as not identifiable), not
    // an error for glog to print on stderr.
    const int saved = FLAGS_minloglevel;
    FLAGS_minloglevel = google::GLOG_FATAL;
    res.identifiable = cov.Compute(pairs, &problem);
    FLAGS_minloglevel = saved;
  }
  if (res.identifiable) {
    // Ceres' covariance is (J^T J)^-1 of the scaled residuals e / sqrt(n); sigma^2 (J_e^T J_e)^-1
    // with sigma^2 = sum e^2 / (n - k) = 2 n C / (n - k) gives 2 C / (n - k) times it.
    const double k = double(o.fit.size());
    const double factor = 2 * summary.final_cost / std::max(1.0, double(n) - k);
    for (ParamId id : o.fit) {
      double c = 0;
      cov.GetCovarianceBlock(&res.estimate[id], &res.estimate[id], &c);
      res.std_error[size_t(id)] = std::sqrt(std::max(0.0, c * factor));
    }
  }
  return res;
}

}  // namespace cwm::fits
