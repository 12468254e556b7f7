#include "model/model_io.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "random/philox.hpp"

namespace cwm {

ModelConfig config_from_metadata(const io::File& f, const std::string& what) {
  auto it = f.metadata.find("config");
  if (it == f.metadata.end()) throw InputError(what + ": no __metadata__.config (pass --config)");
  ModelConfig c = parse_config_text(it->second, what + " __metadata__.config");
  resolve_reference_version(f, c, std::nullopt, what);
  return c;
}

namespace {
bool has_prefix(const io::File& f, const std::string& prefix) {
  for (const auto& [name, t] : f.tensors)
    if (name.rfind(prefix, 0) == 0) return true;
  return false;
}
}  // namespace

void resolve_reference_version(const io::File& f, ModelConfig& c, std::optional<ReferenceVersion> flag,
                               const std::string& what) {
  const bool v1_tensors = has_prefix(f, "control_net."), lift_tensors = has_prefix(f, "control_lift.");
  if (v1_tensors && lift_tensors)
    throw InputError(what + ": the state dict mixes reference versions: control_net.* (ce47b52f) and control_lift.* (49f8c782)");
  const ReferenceVersion sd = v1_tensors ? ReferenceVersion::V1 : ReferenceVersion::V2;
  auto contradiction = [&](const std::string& who, ReferenceVersion v) {
    throw InputError(what + ": " + who + " says reference version " + reference_version_name(v) + ", but the state dict " +
                     (v1_tensors ? "has" : "has no") + " control_net.* (reference version " + reference_version_name(sd) + ")");
  };
  if (c.control_dim > 0 && sd == ReferenceVersion::V1) contradiction("the config's control_dim", ReferenceVersion::V2);
  auto it = f.metadata.find("reference_version");
  if (it != f.metadata.end()) {
    const ReferenceVersion meta = parse_reference_version(it->second, what + " __metadata__.reference_version");
    if (meta != sd) contradiction("__metadata__.reference_version", meta);
  }
  if (flag && *flag != sd) contradiction("--reference-version", *flag);
  c.version = sd;
  if (sd != ReferenceVersion::V2) return;
  const int C = c.action_width(), D = c.latent_dim;
  auto lift = f.tensors.find("control_lift.weight");
  if (lift != f.tensors.end() && lift->second.shape.size() == 2 && lift->second.shape[1] != C)
    throw InputError(what + ": control_dim " + std::to_string(C) + (c.control_dim > 0 ? "" : " (= action_dim)") +
                     " does not match control_lift.weight " + io::shape_string(lift->second.shape) + " (C = " +
                     std::to_string(lift->second.shape[1]) + ")");
  if (C != D && !lift_tensors)
    throw InputError(what + ": control_dim " + std::to_string(C) + " != latent_dim " + std::to_string(D) +
                     " needs a control_lift, but the state dict has no control_lift.*");
  if (C == D && lift_tensors)
    throw InputError(what + ": control_dim = latent_dim = " + std::to_string(D) +
                     " means the identity lift, but the state dict has control_lift.*");
}

WorldModelParams<double> params_from_state_dict(const io::File& f, const ModelConfig& c, const std::string& what) {
  WorldModelParams<double> w;
  std::vector<std::string> problems;
  std::set<std::string> expected;
  const auto tri = upper_triangle(c.latent_dim);
  visit_params<double>(w, c, [&](const std::string& name, Mat<double>& m, const std::vector<int64_t>& shape, ParamRole role) {
    expected.insert(name);
    auto it = f.tensors.find(name);
    if (it == f.tensors.end()) {
      problems.push_back("missing " + name + " " + io::shape_string(shape));
      return;
    }
    const io::Tensor& t = it->second;
    if (t.shape != shape) {
      problems.push_back(name + " has shape " + io::shape_string(t.shape) + ", expected " + io::shape_string(shape));
      return;
    }
    const auto [rows, cols] = matrix_layout(shape);
    if (role == ParamRole::Index) {
      if (t.dtype != io::DType::I64) {
        problems.push_back(name + " must be I64, got " + io::dtype_name(t.dtype));
        return;
      }
      const auto v = t.to_int64();
      m.resize(rows, 1);
      const bool is_rows = name.find("_tri_rows") != std::string::npos;
      for (Index i = 0; i < rows; ++i) {
        m(i, 0) = double(v[i]);
        const int want = is_rows ? tri[i].first : tri[i].second;
        if (v[i] != want) {
          problems.push_back(name + " is not the row-major strict upper triangle");
          return;
        }
      }
      return;
    }
    if (t.dtype != io::DType::F64 && t.dtype != io::DType::F32) {
      problems.push_back(name + " must be F64 or F32, got " + io::dtype_name(t.dtype));
      return;
    }
    m.resize(rows, cols);
    t.copy_doubles_to(m.data());  // one copy: loading the weights is most of a small rollout's process
    if (!m.allFinite()) problems.push_back(name + " contains NaN or Inf");
  });
  for (const auto& [name, t] : f.tensors)
    if (!expected.count(name)) problems.push_back("unexpected " + name);
  if (!problems.empty()) {
    std::string msg = what + ": " + std::to_string(problems.size()) + " state-dict problem(s): ";
    for (size_t i = 0; i < problems.size(); ++i) msg += (i ? "; " : "") + problems[i];
    throw InputError(msg);
  }
  return w;
}

io::File state_dict(WorldModelParams<double>& w, const ModelConfig& c, bool f32) {
  io::File f;
  visit_params<double>(w, c, [&](const std::string& name, Mat<double>& m, const std::vector<int64_t>& shape, ParamRole role) {
    if (role == ParamRole::Index) {
      std::vector<int64_t> v(m.size());
      for (Index i = 0; i < m.size(); ++i) v[i] = static_cast<int64_t>(m.data()[i]);
      f.tensors[name] = io::Tensor::from_int64(io::DType::I64, shape, v);
    } else {
      f.tensors[name] = io::Tensor::from_doubles(f32 ? io::DType::F32 : io::DType::F64, shape,
                                                 std::vector<double>(m.data(), m.data() + m.size()));
    }
  });
  f.metadata["config"] = to_json_text(c);
  f.metadata["reference_version"] = reference_version_name(c.version);
  return f;
}

WorldModelParams<double> init_params(const ModelConfig& c, uint64_t seed) {
  WorldModelParams<double> w;
  const int D = c.latent_dim, d = c.d_model;
  const auto tri = upper_triangle(D);
  uint64_t tensor = 0;
  visit_params<double>(w, c, [&](const std::string& name, Mat<double>& m, const std::vector<int64_t>& shape, ParamRole role) {
    const auto [rows, cols] = matrix_layout(shape);
    m.resize(rows, cols);
    const uint64_t id = tensor++;
    auto normal = [&](Index i) { return philox_normal(seed, id, uint64_t(i), 0); };
    auto ends_with = [&](const std::string& s) { return name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0; };
    if (role == ParamRole::Index) {
      const bool is_rows = ends_with("_tri_rows");
      for (Index i = 0; i < rows; ++i) m(i, 0) = is_rows ? tri[i].first : tri[i].second;
    } else if (role == ParamRole::Buffer) {  // _u: a normalised standard normal
      for (Index i = 0; i < m.size(); ++i) m.data()[i] = normal(i);
      m /= std::max(m.norm(), 1e-12);
    } else if (ends_with("chart_embeddings") || ends_with("action_tok.weight") || ends_with("pos_embed")) {
      for (Index i = 0; i < m.size(); ++i) m.data()[i] = 0.02 * normal(i);
    } else if (ends_with("chart_centers")) {  // 0.3 normalize(N(0, I)) per row
      for (Index i = 0; i < m.size(); ++i) m.data()[i] = normal(i);
      for (Index r = 0; r < rows; ++r) m.row(r) *= 0.3 / std::max(m.row(r).norm(), 1e-12);
    } else if (ends_with("W_Qzv")) {
      m.setZero();
    } else if (ends_with("W_Q_gamma")) {
      m.setZero();
      for (int a = 0; a < std::min(D, d); ++a)
        for (int i = 0; i < D; ++i)
          for (int j = 0; j < D; ++j) {
            if ((i == a) != (j == a)) m(a, i * D + j) = 0.01;
            else if (i == j && i != a) m(a, i * D + j) = -0.01;
          }
    } else {  // linear and spectral weights: uniform in +-1/sqrt(fan_in)
      const double bound = 1.0 / std::sqrt(double(shape.back()));
      for (Index i = 0; i < m.size(); ++i) m.data()[i] = bound * (2.0 * philox_normal_uniform(seed, (1ull << 40) + id, uint64_t(i), 1) - 1.0);
    }
  });
  return w;
}

WorldModel<double> world_model_from_file(const io::File& f, const std::string& config_override,
                                         std::optional<ReferenceVersion> version, const std::string& what) {
  ModelConfig c;
  if (config_override.empty()) {
    auto it = f.metadata.find("config");
    if (it == f.metadata.end()) throw InputError(what + ": no __metadata__.config (pass --config)");
    c = parse_config_text(it->second, what + " __metadata__.config");
  } else {
    c = parse_config_text(config_override, "--config");
  }
  resolve_reference_version(f, c, version, what);
  return WorldModel<double>(c, params_from_state_dict(f, c, what));
}

WorldModel<double> load_world_model(const std::string& path, const std::string& config_override,
                                    std::optional<ReferenceVersion> version) {
  return world_model_from_file(io::read(path), config_override, version, path);
}

int64_t parameter_count(WorldModelParams<double>& w, const ModelConfig& c, bool trainable_only) {
  int64_t n = 0;
  visit_params<double>(w, c, [&](const std::string&, Mat<double>& m, const std::vector<int64_t>&, ParamRole role) {
    if (!trainable_only || role == ParamRole::Weight) n += m.size();
  });
  return n;
}

}  // namespace cwm
