#include "train/curl_instruments.hpp"

#include <limits>

#include "model/rollout.hpp"
#include "train/quantile.hpp"

namespace cwm::train {

std::vector<std::pair<std::string, double>> CurlInstruments::named() const {
  return {{"curl_T_q05", T_q05},
          {"curl_T_q50", T_q50},
          {"curl_T_q95", T_q95},
          {"curl_T_max", T_max},
          {"curl_angle_q50", angle_q50},
          {"curl_angle_q95", angle_q95},
          {"curl_angle_max", angle_max},
          {"curl_ratio_min", ratio_min},
          {"curl_ratio_q05", ratio_q05},
          {"curl_ratio_q50", ratio_q50},
          {"curl_ratio_q95", ratio_q95},
          {"curl_ratio_max", ratio_max},
          {"curl_friction_q50", friction_q50},
          {"curl_friction_q95", friction_q95},
          {"curl_reflect_fraction", reflect_fraction}};
}

namespace {
std::vector<double> sorted_field(const std::vector<CurlSample>& samples, double CurlSample::*field) {
  std::vector<double> v;
  v.reserve(samples.size());
  for (const CurlSample& s : samples) v.push_back(s.*field);
  std::sort(v.begin(), v.end());
  return v;
}
}  // namespace

CurlInstruments summarize_curl(const std::vector<CurlSample>& samples) {
  const std::vector<double> T = sorted_field(samples, &CurlSample::T), angle = sorted_field(samples, &CurlSample::angle),
                            ratio = sorted_field(samples, &CurlSample::ratio),
                            friction = sorted_field(samples, &CurlSample::friction);
  CurlInstruments r;
  r.T_q05 = sorted_quantile(T, 0.05), r.T_q50 = sorted_quantile(T, 0.5), r.T_q95 = sorted_quantile(T, 0.95);
  r.T_max = sorted_quantile(T, 1.0);
  r.angle_q50 = sorted_quantile(angle, 0.5), r.angle_q95 = sorted_quantile(angle, 0.95), r.angle_max = sorted_quantile(angle, 1.0);
  r.ratio_min = sorted_quantile(ratio, 0.0), r.ratio_q05 = sorted_quantile(ratio, 0.05);
  r.ratio_q50 = sorted_quantile(ratio, 0.5), r.ratio_q95 = sorted_quantile(ratio, 0.95), r.ratio_max = sorted_quantile(ratio, 1.0);
  r.friction_q50 = sorted_quantile(friction, 0.5), r.friction_q95 = sorted_quantile(friction, 0.95);
  long reflected = 0;
  for (const CurlSample& s : samples) reflected += s.reflect;
  r.reflect_fraction = samples.empty() ? std::numeric_limits<double>::quiet_NaN() : double(reflected) / double(samples.size());
  return r;
}

namespace {
RolloutOutput<double> observed_rollout(const WorldModel<double>& m, const Phase2Batch& batch, NoiseSource<double>& noise,
                                       const StepParams& par, std::vector<CurlSample>& samples) {
  if (m.config().use_jump)
    throw InputError("the curl instruments measure the Phase-2 rollout: the model must run with jumps off (use_jump false)");
  validate_phase2_batch(batch, m.config());
  return rollout(m, batch.z0, batch.actions, batch.rw0, noise, seed_scheme(), par, CurlObserver<double>(samples));
}
}  // namespace

std::vector<CurlSample> record_curl(const WorldModel<double>& m, const Phase2Batch& batch, NoiseSource<double>& noise,
                                    const StepParams& par) {
  std::vector<CurlSample> samples;
  observed_rollout(m, batch, noise, par, samples);
  return samples;
}

RolloutReadings evaluate_with_curl(const WorldModel<double>& m, const Phase2Batch& batch, NoiseSource<double>& noise,
                                   const StepParams& par) {
  std::vector<CurlSample> samples;
  const RolloutOutput<double> o = observed_rollout(m, batch, noise, par, samples);
  return {instruments_of(o, batch, m.config()), summarize_curl(samples)};
}

}  // namespace cwm::train
