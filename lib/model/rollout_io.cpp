#include "model/rollout_io.hpp"

#include <cmath>
#include <span>

namespace cwm {
namespace {

const io::Tensor& float_tensor(const io::File& f, const std::string& name, const std::string& what, size_t rank) {
  if (!f.has(name)) throw InputError(what + ": missing tensor " + name);
  const io::Tensor& t = f.at(name);
  if (t.dtype != io::DType::F64 && t.dtype != io::DType::F32)
    throw InputError(what + ": " + name + " must be F64 or F32, got " + io::dtype_name(t.dtype));
  if (t.shape.size() != rank)
    throw InputError(what + ": " + name + " must have rank " + std::to_string(rank) + ", got shape " + io::shape_string(t.shape));
  return t;
}

void check_finite(std::span<const double> v, const std::string& name, const std::string& what) {
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) throw InputError(what + ": " + name + " contains NaN or Inf (element " + std::to_string(i) + ")");
}

void expect_dim(int64_t got, int64_t want, const std::string& name, const std::string& axis, const std::string& what) {
  if (got != want)
    throw InputError(what + ": " + name + " has " + axis + " = " + std::to_string(got) + ", the model expects " + std::to_string(want));
}

}  // namespace

RolloutInputs read_rollout_inputs(const io::File& f, const ModelConfig& c, const std::string& what) {
  const io::Tensor& tz = float_tensor(f, "input.z0", what, 2);
  const io::Tensor& ta = float_tensor(f, "input.actions", what, 3);
  const io::Tensor& tr = float_tensor(f, "input.rw0", what, 2);
  const int64_t B = tz.shape[0];
  if (B < 1) throw InputError(what + ": input.z0 has batch size 0");
  expect_dim(tz.shape[1], c.latent_dim, "input.z0", "D", what);
  expect_dim(ta.shape[0], B, "input.actions", "B", what);
  if (ta.shape[1] < 1) throw InputError(what + ": input.actions has horizon H = 0");
  expect_dim(ta.shape[2], c.action_width(), "input.actions", "A", what);
  expect_dim(tr.shape[0], B, "input.rw0", "B", what);
  expect_dim(tr.shape[1], c.num_charts, "input.rw0", "K", what);

  RolloutInputs in;
  in.B = B, in.H = ta.shape[1];
  // One copy per input (into the matrix), checked there: a call's overhead is these copies.
  in.z0 = io::as_matrix(tz, "input.z0", tz.shape);
  in.actions = io::as_matrix(ta, "input.actions", ta.shape);
  in.rw0 = io::as_matrix(tr, "input.rw0", tr.shape);
  auto values = [](const Mat<double>& m) { return std::span<const double>(m.data(), size_t(m.size())); };
  check_finite(values(in.z0), "input.z0", what), check_finite(values(in.actions), "input.actions", what);
  check_finite(values(in.rw0), "input.rw0", what);
  for (Index b = 0; b < B; ++b) {
    const double r = in.z0.row(b).norm();
    if (!(r < 1.0)) throw InputError(what + ": input.z0 row " + std::to_string(b) + " has |z| = " + std::to_string(r) + " >= 1 (outside the ball)");
    if ((in.rw0.row(b).array() < 0).any()) throw InputError(what + ": input.rw0 row " + std::to_string(b) + " has a negative router weight");
    const double s = in.rw0.row(b).sum();
    if (std::abs(s - 1.0) > 1e-6) throw InputError(what + ": input.rw0 row " + std::to_string(b) + " sums to " + std::to_string(s) + ", not 1 (within 1e-6)");
  }
  if (f.has("input.noise")) {
    const io::Tensor& tn = float_tensor(f, "input.noise", what, 4);
    const std::vector<int64_t> want = {in.H, c.n_refine_steps, B, c.latent_dim};
    if (tn.shape != want)
      throw InputError(what + ": input.noise has shape " + io::shape_string(tn.shape) + ", expected [H, N, B, D] = " + io::shape_string(want));
    in.noise = tn.to_doubles();
    check_finite(*in.noise, "input.noise", what);
  }
  return in;
}

io::File rollout_outputs(const RolloutOutput<double>& o, const ModelConfig& c, const std::string& prefix) {
  const int64_t B = o.B, H = o.H;
  io::File f;
  visit_rollout_matrices(o, c, [&](const std::string& n, const Mat<double>& m, std::vector<int64_t> shape) {
    f.tensors[prefix + n] = io::from_matrix(m, std::move(shape));
  });
  f.tensors[prefix + "energy_var"] = io::from_matrix(Mat<double>::Constant(1, 1, o.energy_var), {1});
  std::vector<int64_t> j(o.jumped.begin(), o.jumped.end());
  f.tensors[prefix + "jumped"] = io::Tensor::from_int64(io::DType::U8, {B, H}, j);
  f.metadata["config"] = to_json_text(c);
  return f;
}

}  // namespace cwm
