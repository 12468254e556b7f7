#include "train/eval_log.hpp"

#include <algorithm>
#include <filesystem>

#include "random/noise.hpp"
#include "train/curl_instruments.hpp"
#include "train/trainer.hpp"

namespace cwm::train {

namespace {
bool is_term(const std::vector<std::string>& terms, const std::string& name) {
  return std::find(terms.begin(), terms.end(), name) != terms.end();
}
}  // namespace

std::vector<std::string> eval_log_columns(const std::vector<std::string>& terms) {
  std::vector<std::string> c = {"step", "epoch"};
  for (const std::string& t : terms) c.push_back("eval_" + t);
  for (const auto& [name, v] : Instruments{}.named())
    if (!is_term(terms, name)) c.push_back("eval_" + name);
  for (const auto& [name, v] : CurlInstruments{}.named()) c.push_back(name);
  return c;
}

EvalLog::EvalLog(EvalLogSettings settings, long steps_done) : s_(std::move(settings)) {
  if (s_.every < 1) throw InputError("--eval-every must be >= 1 (got " + std::to_string(s_.every) + ")");
  const std::vector<std::string> columns = eval_log_columns(s_.terms);
  if (steps_done == 0) {
    log_ = TrainingLog::create(s_.path, columns, s_.provenance);
    fresh_ = true;
    return;
  }
  const long every = s_.every;
  log_ = TrainingLog::continue_existing(s_.path, columns, s_.provenance, [&](double step) {
    const long k = long(step);
    const bool kept = double(k) == step && k <= steps_done && k % every == 0;
    if (kept) last_ = std::max(last_, k);
    return kept;
  });
}

void EvalLog::after_step(long step, const WorldModel<double>& m, const Phase2Batch& batch) {
  if (step % s_.every == 0) record(step, m, batch);
}

void EvalLog::record_unless_done(long step, const WorldModel<double>& m, const Phase2Batch& batch) {
  if (step != last_) record(step, m, batch);
}

void EvalLog::discard_if_fresh() {
  if (!fresh_) return;
  std::error_code ec;
  std::filesystem::remove(s_.path, ec);
  log_.reset();
}

void EvalLog::record(long step, const WorldModel<double>& m, const Phase2Batch& batch) {
  std::vector<double> row = {double(step), double(step) / double(s_.steps_per_epoch)};
  PhiloxNoise<double> loss_noise(s_.seed ^ kEvalNoiseKey);
  const LossResult L = phase2_loss_and_grad(m, batch, s_.loss, loss_noise, nullptr, s_.rotation);
  for (const std::string& t : s_.terms) {
    const auto it = L.terms.find(t);
    if (it == L.terms.end()) throw std::logic_error("the loss reports no term '" + t + "'");
    row.push_back(it->second);
  }
  PhiloxNoise<double> rollout_noise(s_.seed ^ kEvalNoiseKey);
  const RolloutReadings r = evaluate_with_curl(m, batch, rollout_noise, phase2_step_params(m, s_.rotation));
  for (const auto& [name, v] : r.rollout.named())
    if (!is_term(s_.terms, name)) row.push_back(v);
  for (const auto& [name, v] : r.curl.named()) row.push_back(v);
  log_->append(row);
  last_ = step;
}

}  // namespace cwm::train
