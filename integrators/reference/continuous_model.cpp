// Right-hand sides and energy of the continuous models (continuous_model.hpp).
#include "integrators/reference/continuous_model.hpp"

namespace cwm::reference {

ModelKind parse_model_kind(const std::string& name) {
  if (name == "stated") return ModelKind::stated;
  if (name == "hamiltonian") return ModelKind::hamiltonian;
  throw InputError("unknown continuous model '" + name + "' (known: stated, hamiltonian)");
}

MetricKind parse_metric(const std::string& name) {
  if (name == "poincare") return MetricKind::poincare;
  if (name == "flat") return MetricKind::flat;
  throw InputError("unknown metric '" + name + "' (known: poincare, flat)");
}

std::string to_string(ModelKind kind) { return kind == ModelKind::stated ? "stated" : "hamiltonian"; }
std::string to_string(MetricKind metric) { return metric == MetricKind::poincare ? "poincare" : "flat"; }

ContinuousModel::ContinuousModel(const Field<double>& field, ModelParams params) : field_(field), params_(params) {}

double ContinuousModel::inv_metric(double r2) const {
  if (params_.metric == MetricKind::flat) return 1.0;
  const double o = 0.5 * (1.0 - r2);
  return o * o;
}

double ContinuousModel::inv_metric_grad_factor(double r2) const {
  return params_.metric == MetricKind::flat ? 0.0 : -(1.0 - r2);
}

void ContinuousModel::rhs(const Mat<double>& z, const Mat<double>& p, Mat<double>& dz, Mat<double>& dp) const {
  const Index B = z.rows(), D = z.cols();
  if (D != dim() || p.rows() != B || p.cols() != D)
    throw InputError("continuous model: z is " + std::to_string(B) + "x" + std::to_string(D) + ", p is " +
                     std::to_string(p.rows()) + "x" + std::to_string(p.cols()) + ", field dimension " +
                     std::to_string(dim()));
  FieldValues<double> fv;
  field_.evaluate(z, fv);
  Mat<double> F;
  const bool curl = field_.has_curl() && params_.beta_curl != 0.0;
  if (curl) field_.curl(z, F);

  dz.resize(B, D);
  dp = -fv.force + fv.control - params_.gamma * p;
  for (Index b = 0; b < B; ++b) {
    const double r2 = z.row(b).squaredNorm();
    const double g = inv_metric(r2);
    dz.row(b) = g * p.row(b);
    if (curl) {
      const Eigen::Map<const Mat<double>> Fb(F.row(b).data(), D, D);
      dp.row(b) += (params_.beta_curl * g) * (Fb * p.row(b).transpose()).transpose();
    }
    if (params_.kind == ModelKind::hamiltonian)
      dp.row(b) -= (0.5 * p.row(b).squaredNorm() * inv_metric_grad_factor(r2)) * z.row(b);
  }
}

void ContinuousModel::rhs(const double* y, double* dydt, Index batch) const {
  Mat<double> z, p, dz, dp;
  unpack_state(y, batch, dim(), z, p);
  rhs(z, p, dz, dp);
  Eigen::Map<Mat<double>> out(dydt, batch, 2 * Index(dim()));
  out.leftCols(dim()) = dz;
  out.rightCols(dim()) = dp;
}

Vec<double> ContinuousModel::energy(const Mat<double>& z, const Mat<double>& p) const {
  FieldValues<double> fv;
  field_.evaluate(z, fv);
  Vec<double> H(z.rows());
  for (Index b = 0; b < z.rows(); ++b)
    H(b) = fv.phi(b, 0) + 0.5 * inv_metric(z.row(b).squaredNorm()) * p.row(b).squaredNorm();
  return H;
}

Vec<double> pack_state(const Mat<double>& z, const Mat<double>& p) {
  if (z.rows() != p.rows() || z.cols() != p.cols())
    throw InputError("state: z is " + std::to_string(z.rows()) + "x" + std::to_string(z.cols()) + " but p is " +
                     std::to_string(p.rows()) + "x" + std::to_string(p.cols()));
  Mat<double> y(z.rows(), 2 * z.cols());
  y.leftCols(z.cols()) = z;
  y.rightCols(z.cols()) = p;
  return Eigen::Map<const Vec<double>>(y.data(), y.size());
}

void unpack_state(const double* y, Index batch, int dim, Mat<double>& z, Mat<double>& p) {
  const Eigen::Map<const Mat<double>> Y(y, batch, 2 * Index(dim));
  z = Y.leftCols(dim);
  p = Y.rightCols(dim);
}

}  // namespace cwm::reference
