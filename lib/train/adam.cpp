#include "train/adam.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "io/json_excerpt.hpp"

namespace cwm::train {

namespace {
bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

ParamGroup param_group_of(const std::string& name) {
  return ends_with(name, ".chart_tok.chart_centers") ? ParamGroup::ChartCenters : ParamGroup::Base;
}

const char* param_group_name(ParamGroup g) { return g == ParamGroup::ChartCenters ? "chart_centers" : "base"; }

Adam::Adam(const ModelConfig& c, const WorldModelParams<double>& like, AdamOptions options) : cfg_(c), o_(options) {
  if (!(o_.lr > 0) || !std::isfinite(o_.lr)) throw InputError("Adam: learning rate must be finite and > 0");
  if (!(o_.beta1 >= 0 && o_.beta1 < 1) || !(o_.beta2 >= 0 && o_.beta2 < 1))
    throw InputError("Adam: betas must be in [0, 1)");
  if (!(o_.eps > 0)) throw InputError("Adam: eps must be > 0");
  if (!(o_.max_grad_norm >= 0) || !std::isfinite(o_.max_grad_norm))
    throw InputError("Adam: max_grad_norm must be finite and >= 0");
  if (!(o_.chart_center_lr_scale >= 0)) throw InputError("Adam: chart_center_lr_scale must be >= 0");
  WorldModelParams<double> copy = like;
  visit_trainable<double>(copy, cfg_, [&](const std::string& name, Mat<double>& m, const std::vector<int64_t>& shape) {
    names_.push_back(name);
    groups_.push_back(param_group_of(name));
    shapes_.push_back(shape);
    m_.push_back(Mat<double>::Zero(m.rows(), m.cols()));
    v_.push_back(Mat<double>::Zero(m.rows(), m.cols()));
  });
}

StepReport Adam::step(WorldModelParams<double>& w, Gradients& g) {
  std::vector<Mat<double>*> grads;
  g.visit([&](const std::string& name, Mat<double>& m, const std::vector<int64_t>&) {
    if (grads.size() >= names_.size() || names_[grads.size()] != name)
      throw std::logic_error("Adam::step: gradients of a different model (at " + name + ")");
    grads.push_back(&m);
  });
  if (grads.size() != names_.size()) throw std::logic_error("Adam::step: gradients of a different model");
  auto active = [&](size_t i) { return !(centers_frozen_ && groups_[i] == ParamGroup::ChartCenters); };

  StepReport r;
  double sq = 0;
  for (size_t i = 0; i < grads.size(); ++i)
    if (active(i)) sq += grads[i]->squaredNorm();
  r.grad_norm = std::sqrt(sq);
  if (!std::isfinite(r.grad_norm)) throw std::runtime_error("non-finite gradient (norm " + std::to_string(r.grad_norm) + ")");
  if (o_.max_grad_norm > 0) {
    r.clip_scale = std::min(1.0, o_.max_grad_norm / (r.grad_norm + 1e-6));
    if (r.clip_scale < 1.0)
      for (size_t i = 0; i < grads.size(); ++i)
        if (active(i)) *grads[i] *= r.clip_scale;
  }

  ++t_;
  const double bc1 = 1.0 - std::pow(o_.beta1, double(t_));
  const double bc2_sqrt = std::sqrt(1.0 - std::pow(o_.beta2, double(t_)));
  size_t i = 0;
  visit_trainable<double>(w, cfg_, [&](const std::string& name, Mat<double>& p, const std::vector<int64_t>&) {
    if (i >= names_.size() || names_[i] != name) throw std::logic_error("Adam::step: weights of a different model (at " + name + ")");
    if (active(i)) {
      const Mat<double>& gi = *grads[i];
      Mat<double>& m = m_[i];
      Mat<double>& v = v_[i];
      const double step_size = group_lr(groups_[i]) / bc1;
      for (Index k = 0; k < p.size(); ++k) {
        const double gk = gi.data()[k];
        m.data()[k] = o_.beta1 * m.data()[k] + (1.0 - o_.beta1) * gk;
        v.data()[k] = o_.beta2 * v.data()[k] + (1.0 - o_.beta2) * gk * gk;
        p.data()[k] -= step_size * m.data()[k] / (std::sqrt(v.data()[k]) / bc2_sqrt + o_.eps);
      }
    }
    ++i;
  });
  return r;
}

namespace {
nlohmann::json options_json(const AdamOptions& o) {
  return {{"lr", o.lr}, {"beta1", o.beta1}, {"beta2", o.beta2}, {"eps", o.eps},
          {"chart_center_lr_scale", o.chart_center_lr_scale}, {"max_grad_norm", o.max_grad_norm}};
}
}  // namespace

void Adam::save(io::File& f, const std::string& prefix) const {
  for (size_t i = 0; i < names_.size(); ++i) {
    f.tensors[prefix + "exp_avg." + names_[i]] = io::from_matrix(m_[i], shapes_[i]);
    f.tensors[prefix + "exp_avg_sq." + names_[i]] = io::from_matrix(v_[i], shapes_[i]);
  }
  nlohmann::json s = {{"step", t_}, {"chart_centers_frozen", centers_frozen_}, {"options", options_json(o_)}};
  f.metadata[prefix + "state"] = s.dump();
}

void Adam::load(const io::File& f, const std::string& prefix) {
  const auto it = f.metadata.find(prefix + "state");
  if (it == f.metadata.end()) throw InputError(f.source + ": no optimiser state (__metadata__." + prefix + "state)");
  nlohmann::json s;
  try {
    s = nlohmann::json::parse(it->second);
  } catch (const nlohmann::json::exception&) {
    throw InputError(f.source + ": __metadata__." + prefix + "state is not JSON");
  }
  if (!s.contains("options") || s["options"] != options_json(o_))
    throw InputError(f.source + ": optimiser options " + (s.contains("options") ? io::json_quote(s["options"]) : "?") +
                     " differ from this run's " + options_json(o_).dump());
  std::vector<Mat<double>> m(names_.size()), v(names_.size());
  for (size_t i = 0; i < names_.size(); ++i) {
    const std::string a = prefix + "exp_avg." + names_[i], b = prefix + "exp_avg_sq." + names_[i];
    m[i] = io::as_matrix(f.at(a), a, shapes_[i]);
    v[i] = io::as_matrix(f.at(b), b, shapes_[i]);
  }
  try {
    t_ = s.at("step").get<int64_t>();
    centers_frozen_ = s.at("chart_centers_frozen").get<bool>();
  } catch (const nlohmann::json::exception&) {
    throw InputError(f.source + ": __metadata__." + prefix + "state lacks step / chart_centers_frozen");
  }
  m_ = std::move(m);
  v_ = std::move(v);
}

}  // namespace cwm::train
