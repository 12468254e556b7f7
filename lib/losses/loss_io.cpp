#include "losses/loss_io.hpp"

#include <cmath>

#include "model/rollout_io.hpp"

namespace cwm {
namespace {

const io::Tensor& tensor(const io::File& f, const std::string& name, const std::string& what,
                         const std::vector<int64_t>& shape, bool integer) {
  if (!f.has(name)) throw InputError(what + ": missing tensor " + name);
  const io::Tensor& t = f.at(name);
  const bool is_int = t.dtype == io::DType::I64 || t.dtype == io::DType::U8;
  const bool is_float = t.dtype == io::DType::F64 || t.dtype == io::DType::F32;
  if (integer ? !is_int : !is_float)
    throw InputError(what + ": " + name + " must be " + (integer ? "I64" : "F64 or F32") + ", got " + io::dtype_name(t.dtype));
  if (t.shape != shape)
    throw InputError(what + ": " + name + " has shape " + io::shape_string(t.shape) + ", expected " + io::shape_string(shape));
  if (!integer)
    for (double v : t.to_doubles())
      if (!std::isfinite(v)) throw InputError(what + ": " + name + " contains NaN or Inf");
  return t;
}

Mat<double> matrix(const io::File& f, const std::string& name, const std::string& what, const std::vector<int64_t>& shape) {
  return io::as_matrix(tensor(f, name, what, shape, false), name, shape);
}

std::vector<int> labels(const io::File& f, const std::string& name, const std::string& what,
                        const std::vector<int64_t>& shape, int K) {
  std::vector<int> out;
  for (int64_t v : tensor(f, name, what, shape, true).to_int64()) {
    if (v < 0 || v >= K)
      throw InputError(what + ": " + name + " holds chart index " + std::to_string(v) + " outside [0, " + std::to_string(K) + ")");
    out.push_back(int(v));
  }
  return out;
}

}  // namespace

LossInputs read_loss_inputs(const io::File& f, const ModelConfig& c, const std::string& what) {
  const RolloutInputs in = read_rollout_inputs(f, c, what);
  const int64_t B = in.B, H = in.H, D = c.latent_dim, K = c.num_charts, N = c.n_refine_steps;
  LossInputs L;
  Phase2Batch& p = L.phase2;
  p.z0 = in.z0, p.actions = in.actions, p.rw0 = in.rw0;
  p.z_targets = matrix(f, "loss.input.z_targets", what, {B, H, D});
  p.chart_targets = labels(f, "loss.input.chart_targets", what, {B, H}, int(K));
  if (f.has("loss.input.noise")) L.phase2_noise = tensor(f, "loss.input.noise", what, {H, N, B, D}, false).to_doubles();
  const int64_t M = std::min<int64_t>(B * H, kPoissonMaxPoints);
  if (f.has("loss.input.pde_probes")) {
    const Mat<double> r = matrix(f, "loss.input.pde_probes", what, {kPoissonProbes, M, D});
    std::vector<Mat<double>> probes;
    for (int k = 0; k < kPoissonProbes; ++k) probes.push_back(Eigen::Map<const Mat<double>>(r.row(k).data(), M, D));
    p.pde_probes = probes;
  }
  if (f.has("loss.input.pde_perm")) {
    const io::Tensor& t = f.at("loss.input.pde_perm");
    if (t.dtype != io::DType::I64 || t.shape.size() != 1)
      throw InputError(what + ": loss.input.pde_perm must be a rank-1 I64 tensor, got " + io::dtype_name(t.dtype) + " " + io::shape_string(t.shape));
    p.pde_perm = t.to_int64();
  }
  validate_phase2_batch(p, c);

  DiffusionBatch& d = L.diffusion;
  d.z_all = p.z_targets;
  d.rw_all = matrix(f, "loss.input.rw_all", what, {B, H, K});
  d.K_all = labels(f, "loss.input.K_all", what, {B, H}, int(K));
  d.actions = p.actions;
  validate_diffusion_batch(d, c);

  auto it = f.metadata.find("loss_config");
  if (it != f.metadata.end()) L.loss_config = parse_loss_config_text(it->second, what + " __metadata__.loss_config");
  return L;
}

io::File loss_outputs(const ModelConfig& c, const LossResult& phase2, const LossResult& diffusion,
                      const Gradients* grad_phase2, const Gradients* grad_diffusion) {
  io::File f;
  for (const auto& [name, v] : phase2.terms) f.tensors["loss.phase2." + name] = io::from_matrix(Mat<double>::Constant(1, 1, v), {1});
  for (const auto& [name, v] : diffusion.terms)
    f.tensors["loss.diffusion." + name] = io::from_matrix(Mat<double>::Constant(1, 1, v), {1});
  auto put_grads = [&](const Gradients* g, const std::string& prefix) {
    if (!g) return;
    Gradients copy = *g;
    copy.visit([&](const std::string& name, Mat<double>& m, const std::vector<int64_t>& shape) {
      f.tensors[prefix + name] = io::from_matrix(m, shape);
    });
  };
  put_grads(grad_phase2, "grad.phase2.");
  put_grads(grad_diffusion, "grad.diffusion.");
  f.metadata["config"] = to_json_text(c);
  return f;
}

}  // namespace cwm
