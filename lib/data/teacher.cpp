#include "data/teacher.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "random/philox.hpp"
#include "geometry/poincare.hpp"
#include "integrators/fields/analytic.hpp"
#include "integrators/schemes/integrate.hpp"
#include "random/noise.hpp"
#include "model/rollout.hpp"

namespace cwm::data {

namespace {
// Draw streams (random/philox.hpp).
enum Stream : std::uint32_t {
  kCenters = 1,
  kControl,
  kRotation,
  kStartChart,
  kStartOffset,
  kActions,
  kJump,
  kJumpTarget,
  kJumpOffset,
};

void check_options(const TeacherOptions& o, const ModelConfig& c) {
  auto fail = [](const std::string& m) { throw InputError("make-data: " + m); };
  if (o.sequences < 1) fail("--sequences must be >= 1");
  if (o.length < 2) fail("--length must be >= 2 (one transition at least)");
  if (o.substeps < 1) fail("substeps must be >= 1");
  if (!(o.center_radius > 0 && o.center_radius < 0.99)) fail("--center-radius must be in (0, 0.99)");
  if (!(o.start_spread >= 0 && std::isfinite(o.start_spread))) fail("--start-spread must be finite and >= 0");
  if (!(o.velocity_scale >= 0 && std::isfinite(o.velocity_scale))) fail("--velocity-scale must be finite and >= 0");
  if (!std::isfinite(o.control_gain)) fail("--control-gain must be finite");
  if (!(o.action_correlation >= 0 && o.action_correlation < 1)) fail("--action-correlation must be in [0, 1)");
  if (!(o.jump_probability >= 0 && o.jump_probability <= 1)) fail("--jump-probability must be in [0, 1]");
  if (o.jump_probability > 0 && c.num_charts < 2) fail("jumps need at least two charts");
  if (!(o.router_temperature > 0 && std::isfinite(o.router_temperature))) fail("--router-temperature must be finite and > 0");
}

// lambda(z)^2 R z per row: the teacher's momentum at z.
Mat<double> teacher_momentum(const Mat<double>& z, const Mat<double>& R) {
  const Vec<double> l = geom::conformal_factor(z);
  return geom::scale_rows(Vec<double>(l.array() * l.array()), Mat<double>(z * R.transpose()));
}

// A point near center c: exp_c(spread xi).
Mat<double> near_center(const Mat<double>& c, double spread, std::uint64_t seed, std::uint32_t stream, std::uint64_t i) {
  Mat<double> v(1, c.cols());
  for (Index d = 0; d < c.cols(); ++d) v(0, d) = spread * philox_gauss(seed, stream, i, std::uint32_t(d));
  return geom::project_to_ball(geom::exp_map(c, v));
}

nlohmann::json options_json(const TeacherOptions& o) {
  return {{"sequences", o.sequences},         {"length", o.length},
          {"seed", o.seed},                   {"substeps", o.substeps},
          {"center_radius", o.center_radius}, {"start_spread", o.start_spread},
          {"velocity_scale", o.velocity_scale}, {"control_gain", o.control_gain},
          {"action_correlation", o.action_correlation}, {"jump_probability", o.jump_probability},
          {"router_temperature", o.router_temperature}};
}

nlohmann::json with_noise_seed(nlohmann::json j, const TeacherOptions& o) {
  if (o.noise_seed) j["noise_seed"] = *o.noise_seed;
  return j;
}
}  // namespace

StepParams step_params_of(const ModelConfig& c) {
  StepParams p = reference_step_params(c);
  p.rotation_on = true;  // the teacher's curl rotates whether or not the model has Boris
  return p;
}

Mat<double> teacher_chart_centers(const ModelConfig& c, double radius, std::uint64_t seed) {
  Mat<double> C(c.num_charts, c.latent_dim);
  for (Index k = 0; k < C.rows(); ++k)
    for (Index d = 0; d < C.cols(); ++d) C(k, d) = philox_gauss(seed, kCenters, std::uint64_t(k), std::uint32_t(d));
  return radius * geom::normalize(C);
}

void chart_labels(const Mat<double>& z, const Mat<double>& centers, double temperature, std::vector<int>& labels,
                  Mat<double>& router_weights) {
  const Index R = z.rows(), K = centers.rows();
  Mat<double> dist(R, K);
  for (Index k = 0; k < K; ++k) dist.col(k) = geom::distance(z, Mat<double>(centers.row(k).replicate(R, 1)));
  labels.resize(size_t(R));
  router_weights.resize(R, K);
  for (Index r = 0; r < R; ++r) {
    Index best = 0;
    for (Index k = 1; k < K; ++k)
      if (dist(r, k) < dist(r, best)) best = k;
    labels[size_t(r)] = int(best);
    const RowVec<double> e = (-(dist.row(r).array() - dist(r, best)) / temperature).exp().matrix();
    router_weights.row(r) = e / e.sum();
  }
}

LatentDataset generate_teacher_data(const Field<double>& base, const ModelConfig& c, const StepParams& step,
                                    const TeacherOptions& o, const std::optional<Mat<double>>& given_centers) {
  check_options(o, c);
  const Index S = o.sequences, T = o.length, D = c.latent_dim, A = c.action_width(), K = c.num_charts;
  if (base.dim() != D)
    throw InputError("make-data: teacher '" + base.name() + "' has dimension " + std::to_string(base.dim()) +
                     ", the model's latent_dim is " + std::to_string(D));
  const std::uint64_t seed = o.seed;
  LatentDataset ds;
  ds.S = S, ds.T = T, ds.D = D, ds.K = K, ds.A = A;
  if (given_centers) {
    if (given_centers->rows() != K || given_centers->cols() != D)
      throw InputError("make-data: chart centers are [" + std::to_string(given_centers->rows()) + ", " +
                       std::to_string(given_centers->cols()) + "], the model needs [" + std::to_string(K) + ", " +
                       std::to_string(D) + "]");
    ds.chart_centers = *given_centers;
  } else {
    ds.chart_centers = teacher_chart_centers(c, o.center_radius, seed);
  }
  const Mat<double>& C = ds.chart_centers;

  Mat<double> G(D, A), X(D, D);
  for (Index i = 0; i < D; ++i)
    for (Index j = 0; j < A; ++j) G(i, j) = philox_gauss(seed, kControl, std::uint64_t(i), std::uint32_t(j)) / std::sqrt(double(A));
  for (Index i = 0; i < D; ++i)
    for (Index j = 0; j < D; ++j) X(i, j) = philox_gauss(seed, kRotation, std::uint64_t(i), std::uint32_t(j));
  Mat<double> R = X - X.transpose();
  const double sigma = Eigen::JacobiSVD<Mat<double>>(R).singularValues()(0);
  R *= sigma > 0 ? o.velocity_scale / sigma : 0.0;

  // Actions.
  ds.actions.resize(S, T * A);
  const double rho = o.action_correlation, nu = std::sqrt(1.0 - rho * rho);
  for (Index s = 0; s < S; ++s)
    for (Index t = 0; t < T; ++t)
      for (Index j = 0; j < A; ++j) {
        const double xi = philox_gauss(seed, kActions, std::uint64_t(s * T + t), std::uint32_t(j));
        ds.actions(s, t * A + j) = t == 0 ? xi : rho * ds.actions(s, (t - 1) * A + j) + nu * xi;
      }

  // Starts.
  Mat<double> z(S, D);
  for (Index s = 0; s < S; ++s) {
    const Index k = std::min<Index>(K - 1, Index(philox_unit(seed, kStartChart, std::uint64_t(s), 0) * double(K)));
    z.row(s) = near_center(Mat<double>(C.row(k)), o.start_spread, seed, kStartOffset, std::uint64_t(s)).row(0);
  }
  Mat<double> p = teacher_momentum(z, R);

  TeacherField<double> field(base, G, o.control_gain);
  Stepper<double> stepper(seed_scheme(), step);
  PhiloxNoise<double> noise(o.noise_seed ? *o.noise_seed : seed ^ kTeacherNoiseKey);
  ds.z_all.resize(S, T * D);
  ds.z_all.leftCols(D) = z;
  for (Index t = 1; t < T; ++t) {
    field.set_actions(Mat<double>(ds.actions.middleCols((t - 1) * A, A)));
    stepper.invalidate();
    integrate(stepper, z, p, field, noise, o.substeps);
    if (o.jump_probability > 0) {
      std::vector<int> now;
      Mat<double> unused;
      chart_labels(z, C, o.router_temperature, now, unused);
      bool any = false;
      for (Index s = 0; s < S; ++s) {
        const std::uint64_t i = std::uint64_t(s * T + t);
        if (philox_unit(seed, kJump, i, 0) >= o.jump_probability) continue;
        const Index other = std::min<Index>(K - 2, Index(philox_unit(seed, kJumpTarget, i, 0) * double(K - 1)));
        const Index target = (now[size_t(s)] + 1 + other) % K;
        z.row(s) = near_center(Mat<double>(C.row(target)), o.start_spread, seed, kJumpOffset, i).row(0);
        p.row(s) = teacher_momentum(Mat<double>(z.row(s)), R).row(0);
        any = true;
      }
      if (any) stepper.invalidate();
    }
    ds.z_all.middleCols(t * D, D) = z;
  }

  // Labels and router weights, frame by frame.
  ds.rw_all.resize(S, T * K);
  ds.K_all.assign(size_t(S * T), 0);
  for (Index t = 0; t < T; ++t) {
    std::vector<int> lab;
    Mat<double> rw;
    chart_labels(Mat<double>(ds.z_all.middleCols(t * D, D)), C, o.router_temperature, lab, rw);
    ds.rw_all.middleCols(t * K, K) = rw;
    for (Index s = 0; s < S; ++s) ds.K_all[size_t(s * T + t)] = lab[size_t(s)];
  }

  ds.metadata["generator"] = "cwm make-data";
  ds.metadata["teacher"] = field.name();
  ds.metadata["teacher_options"] = with_noise_seed(options_json(o), o).dump();
  ds.metadata["step_params"] = nlohmann::json{{"h", step.h}, {"gamma", step.gamma}, {"T_c", step.T_c},
                                              {"beta_curl", step.beta_curl}, {"F_max", step.F_max},
                                              {"V_alg", step.V_alg}, {"cf_max", step.cf_max}}
                                   .dump();
  ds.metadata["centers"] = given_centers ? "given" : "random";
  validate_dataset(ds, "make-data output");
  return ds;
}

}  // namespace cwm::data
