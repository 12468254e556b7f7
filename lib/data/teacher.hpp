// Synthetic Phase-2 data from a known teacher dynamics on the Poincare ball (issue 5 item 6).
//
// The teacher is the integrator library's own machinery: a force field built from the analytic
// fields (a spec such as "hyperbolic-drive:alpha=0.5+harmonic:omega=2+multiplane-curl:s=2",
// giving potential and curl), plus a control linear in the action, u(a) = gain G a, integrated by
// the Stepper with the reference's BAOAB scheme and the model configuration's constants (h,
// friction, T_c, beta_curl, CFL bounds), `substeps` steps per recorded frame (the model's
// n_refine_steps, so that one frame is one horizon step of the world model's rollout).
//
// Every sequence:
//   - starts near a random chart center: z_0 = exp_{c_k}(start_spread xi), xi ~ N(0, I);
//   - starts with the momentum p_0 = lambda(z_0)^2 R z_0, R = velocity_scale (X - X^T) / |X - X^T|_2
//     (an antisymmetric generator: the initial velocity lambda^-2 p = R z circulates around the
//     origin; a spectral norm <= 1 is exactly what the model's CovariantMomentumInit can represent);
//   - is driven by AR(1) actions a_t = rho a_{t-1} + sqrt(1 - rho^2) xi_t, a_0 = xi_0;
//   - after each frame's integration jumps, with probability jump_probability, to another chart:
//     z = exp_{c_j}(start_spread xi) with j uniform among the other centers, p = lambda^2 R z.
// Labels: K_t = the nearest center in hyperbolic distance; router weights rw_t = softmax_k(-d(z_t,
// c_k) / router_temperature). Chart centers: center_radius times random unit directions, or
// given. All draws are Philox (random/philox.hpp) keyed by the seed; the thermostat noise is
// PhiloxNoise keyed by seed ^ kTeacherNoiseKey (or noise_seed), over the whole batch at once.
#pragma once
#include <cstdint>
#include <optional>
#include <string>

#include "data/latent_dataset.hpp"
#include "integrators/fields/analytic.hpp"
#include "integrators/fields/field.hpp"
#include "integrators/schemes/stepper.hpp"
#include "model/config.hpp"

namespace cwm::data {

inline constexpr std::uint64_t kTeacherNoiseKey = 0x7465616368657221ull;  // "teacher!"

// The base field plus u = gain G a at the current actions [B, A] (set_actions before each frame;
// the Stepper that uses it must then be invalidated).
template <class T>
class TeacherField final : public ForwardingField<T> {
 public:
  TeacherField(const Field<T>& base, Mat<T> G, double gain) : ForwardingField<T>(base), G_(std::move(G)), gain_(gain) {}
  void set_actions(const Mat<T>& a) { u_ = (T(gain_) * (a * G_.transpose())).eval(); }
  void evaluate(const Mat<T>& z, FieldValues<T>& out) const override {
    this->inner().evaluate(z, out);
    out.control += u_;
  }
  // curl_planes() is deliberately hidden: the teacher rotates through the matrix path, the code
  // that generated the shipped model's training data, so scripts/train-default-model.sh keeps
  // reproducing it bit for bit (the plane path agrees only to rounding).
  const std::vector<CurlPlane>* curl_planes() const override { return nullptr; }
  std::string name() const override {
    return this->inner().name() + "+linear-control:gain=" + fields::format_param(gain_);
  }

 private:
  Mat<T> G_;  // [D, A]
  double gain_;
  Mat<T> u_;  // [B, D]
};

struct TeacherOptions {
  Index sequences = 256, length = 16;
  std::uint64_t seed = 0;
  int substeps = 3;
  double center_radius = 0.5;
  double start_spread = 0.1;
  double velocity_scale = 1.0;
  double control_gain = 2.0;
  double action_correlation = 0.8;
  double jump_probability = 0.02;
  double router_temperature = 0.25;
  // Key of the thermostat draws (default: seed ^ kTeacherNoiseKey). Two data sets that differ only
  // in it share centers, starts, actions and jump decisions: their distance is the part of the
  // data no model without the teacher's own noise can predict (the noise floor of the geodesic loss).
  std::optional<std::uint64_t> noise_seed;
};

// The stepper constants of a model configuration (REFERENCE.md 4), as the rollout uses them.
StepParams step_params_of(const ModelConfig& c);

// Random chart centers: center_radius times K unit directions drawn from the seed.
Mat<double> teacher_chart_centers(const ModelConfig& c, double radius, std::uint64_t seed);

// Generates the data set; `centers` [K, D] when given, else teacher_chart_centers. The metadata
// records the teacher, the options and the step parameters. Options out of range throw InputError.
LatentDataset generate_teacher_data(const Field<double>& base, const ModelConfig& c, const StepParams& step,
                                    const TeacherOptions& o, const std::optional<Mat<double>>& centers = std::nullopt);

// Nearest-center labels and router weights of positions z [R, D] against centers [K, D].
void chart_labels(const Mat<double>& z, const Mat<double>& centers, double temperature, std::vector<int>& labels,
                  Mat<double>& router_weights);

}  // namespace cwm::data
