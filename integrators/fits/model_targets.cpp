// Context rows and the drive-free part of the model's force (model_targets.hpp).
#include "integrators/fits/model_targets.hpp"

namespace cwm::fits {

Mat<double> chart_weights_row(int num_charts, int chart) {
  if (chart < -1 || chart >= num_charts)
    throw InputError("chart " + std::to_string(chart) + " outside [0, " + std::to_string(num_charts) +
                     ") (-1: uniform chart weights)");
  if (chart < 0) return Mat<double>::Constant(1, num_charts, 1.0 / num_charts);
  Mat<double> rw = Mat<double>::Zero(1, num_charts);
  rw(0, chart) = 1.0;
  return rw;
}

VectorField without_drive(VectorField f, int dim, double alpha) {
  return [f = std::move(f), drive = fields::HyperbolicDriveField<double>(dim, alpha)](const Mat<double>& z) {
    return Mat<double>(f(z) - drive.gradient(z));
  };
}

}  // namespace cwm::fits
