// The Python module `cwm` (pybind11): the oracle where its users are, in pytest next to a port.
//
//   cwm.load(path) -> {name: ndarray}            cwm.metadata(path) -> {str: str}
//   cwm.save(path, tensors, metadata={})         (atomic, as every cwm output)
//   cwm.Model(state_dict, config) / cwm.Model.load(path)
//     .rollout(z0, actions, rw0, noise=None, seed=0, trace=False) -> the outputs `cwm rollout` writes
//                                                   (+ trace.z, trace.p: every sub-step's state)
//     .loss(inputs, loss_config=None, seed=0)       -> loss.* and grad.* under the golden names
//     .potential / .control / .curl / .chart_logits / .momentum_init / .boltzmann_logits
//   cwm.check(model, inputs, outputs, dtype="float64", stepwise=False) -> report dict
//   cwm.simulate(scheme, field, dt, steps, ...) / cwm.reference(model, solver, field, t_end, init, ...)
//                                                 (simulation_bindings.cpp)
//   cwm.schemes(), cwm.__version__, cwm.reference_versions
//
// Every input is turned into the same safetensors tensors the CLI reads and validated by the
// same code, so a bad input raises cwm.InputError (a ValueError) with the CLI's one-line message.
// Arrays are copied once on the way in and once on the way out (rollout's outputs not at all: numpy
// takes over the matrices); the GIL is released while the model computes.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "check/check_rollout.hpp"
#include "check/substep_trace.hpp"
#include "core/allocator.hpp"
#include "random/noise.hpp"
#include "integrators/schemes/presets.hpp"
#include "io/safetensors.hpp"
#include "losses/loss_config.hpp"
#include "losses/loss_io.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "model/rollout_finite.hpp"
#include "model/rollout_io.hpp"
#include "python/numpy_tensors.hpp"
#include "python/simulation_bindings.hpp"

namespace py = pybind11;

namespace cwm::python {
namespace {

std::string json_text(const py::object& config) {
  if (py::isinstance<py::str>(config)) return config.cast<std::string>();
  return py::module_::import("json").attr("dumps")(config).cast<std::string>();
}

std::optional<ReferenceVersion> version_of(const std::optional<std::string>& v) {
  if (!v) return std::nullopt;
  return parse_reference_version(*v, "--reference-version");  // the CLI's words, as every message here
}

// A [rows, cols] float array argument of a sub-module, validated like a file's tensor.
Mat<double> matrix_arg(const py::handle& obj, const std::string& name, Index cols) {
  const io::Tensor t = to_tensor(obj, name);
  if (t.dtype != io::DType::F64 && t.dtype != io::DType::F32) throw InputError(name + " must be float64 or float32");
  if (t.shape.size() != 2 || t.shape[1] != cols)
    throw InputError(name + " must have shape [B, " + std::to_string(cols) + "], got " + io::shape_string(t.shape));
  const Mat<double> m = io::as_matrix(t, name, t.shape);
  if (!m.allFinite()) throw InputError(name + " contains NaN or Inf");
  return m;
}

py::array matrix_out(const Mat<double>& m) { return to_array(io::from_matrix(m, {m.rows(), m.cols()})); }

class Model {
 public:
  explicit Model(WorldModel<double> m) : m_(std::move(m)) {}

  static Model from_state_dict(const py::dict& state_dict, const py::object& config, const std::optional<std::string>& version) {
    io::File f = to_file(state_dict, py::dict(), "state_dict");
    return Model(world_model_from_file(f, json_text(config), version_of(version), "state_dict"));
  }
  static Model load(const std::string& path, const py::object& config, const std::optional<std::string>& version) {
    const std::string text = config.is_none() ? std::string() : json_text(config);
    return Model(load_world_model(path, text, version_of(version)));
  }

  py::object config() const { return py::module_::import("json").attr("loads")(to_json_text(m_.config())); }
  std::string reference_version() const { return reference_version_name(m_.config().version); }

  py::dict rollout(const py::object& z0, const py::object& actions, const py::object& rw0, const py::object& noise,
                   std::uint64_t seed, bool trace) const {
    py::dict tensors;
    tensors["input.z0"] = z0, tensors["input.actions"] = actions, tensors["input.rw0"] = rw0;
    if (!noise.is_none()) tensors["input.noise"] = noise;
    const RolloutInputs in = read_rollout_inputs(to_file(tensors, py::dict(), "inputs"), m_.config(), "inputs");
    RolloutOutput<double> out;
    std::optional<check::SubStepTrace> t;
    {
      py::gil_scoped_release release;
      std::unique_ptr<NoiseSource<double>> src;
      if (in.noise) src = std::make_unique<TensorNoise<double>>(*in.noise, in.B, m_.config().latent_dim);
      else src = std::make_unique<PhiloxNoise<double>>(seed);
      if (!trace) {
        out = cwm::rollout(m_, in.z0, in.actions, in.rw0, *src);
      } else {  // the state after every sub-step, as cwm.check reads a port's (check/substep_trace.hpp)
        t.emplace(in.H, m_.config().n_refine_steps * static_cast<Index>(seed_scheme().steps.size()), in.B, m_.config().latent_dim);
        check::TraceRecorder<double> recorder(*t);
        out = cwm::rollout(m_, in.z0, in.actions, in.rw0, *src, seed_scheme(), std::nullopt, recorder);
      }
      require_finite_rollout(out);  // the CLI's check and message (model/rollout_finite.hpp)
    }
    // The outputs `cwm rollout` writes (model/rollout_io.hpp), the matrices handed to numpy as
    // they are instead of copied three times on the way through an io::File (call overhead).
    py::dict d;
    visit_rollout_matrices(out, m_.config(), [&](const char* name, Mat<double>& m, const std::vector<int64_t>& shape) {
      d[name] = adopt_matrix(std::move(m), shape);
    });
    d["energy_var"] = adopt_matrix(Mat<double>::Constant(1, 1, out.energy_var), {1});
    py::array_t<uint8_t> jumped({static_cast<py::ssize_t>(out.B), static_cast<py::ssize_t>(out.H)});
    std::copy(out.jumped.begin(), out.jumped.end(), jumped.mutable_data());
    d["jumped"] = jumped;
    if (t) {
      const std::vector<int64_t> shape{t->H, t->S, t->B, t->D};
      d[check::kTraceZ] = to_array(io::Tensor::from_doubles(io::DType::F64, shape, t->z));
      d[check::kTraceP] = to_array(io::Tensor::from_doubles(io::DType::F64, shape, t->p));
    }
    return d;
  }

  py::dict loss(const py::dict& inputs, const py::object& loss_config, std::uint64_t seed) const {
    const LossInputs in = read_loss_inputs(to_file(inputs, py::dict(), "inputs"), m_.config(), "inputs");
    LossConfig cfg;
    if (!loss_config.is_none()) cfg = parse_loss_config_text(json_text(loss_config), "loss_config");
    else if (in.loss_config) cfg = *in.loss_config;
    io::File out;
    {
      py::gil_scoped_release release;
      std::unique_ptr<NoiseSource<double>> noise;
      if (in.phase2_noise) noise = std::make_unique<TensorNoise<double>>(*in.phase2_noise, in.phase2.B(), m_.config().latent_dim);
      else noise = std::make_unique<PhiloxNoise<double>>(seed);
      Gradients g2, gd;
      const LossResult r2 = phase2_loss_and_grad(m_, in.phase2, cfg, *noise, &g2);
      const LossResult rd = diffusion_loss_and_grad(m_, in.diffusion, cfg, &gd);
      out = loss_outputs(m_.config(), r2, rd, &g2, &gd);
    }
    return to_dict(out);
  }

  py::dict potential(const py::object& z, const py::object& rw) const {
    const Mat<double> zm = z_arg(z), rwm = rw_arg(rw, zm.rows());
    Mat<double> force, phi, forward;
    {
      py::gil_scoped_release release;
      m_.potential(zm, rwm, force, phi);
      forward = m_.potential_forward(zm, rwm);
    }
    py::dict d;
    d["force"] = matrix_out(force), d["phi"] = matrix_out(phi), d["forward"] = matrix_out(forward);
    return d;
  }
  py::array control(const py::object& z, const py::object& a, const py::object& rw) const {
    const Mat<double> zm = z_arg(z), am = a_arg(a, zm.rows()), rwm = rw_arg(rw, zm.rows());
    return compute([&] { return m_.control(zm, am, rwm); });
  }
  py::array curl(const py::object& z, const py::object& a) const {
    if (!m_.config().use_boris) throw InputError("curl: the model has no curl field (use_boris false)");
    const Mat<double> zm = z_arg(z), am = a_arg(a, zm.rows());
    return compute([&] { return m_.curl(zm, am); });
  }
  py::array chart_logits(const py::object& z, const py::object& a, const py::object& rw) const {
    const Mat<double> zm = z_arg(z), am = a_arg(a, zm.rows()), rwm = rw_arg(rw, zm.rows());
    return compute([&] { return m_.chart_logits(zm, am, rwm); });
  }
  py::array momentum_init(const py::object& z) const {
    const Mat<double> zm = z_arg(z);
    return compute([&] { return m_.momentum_init(zm); });
  }
  py::array boltzmann_logits(const py::object& z, const py::object& rw) const {
    const Mat<double> zm = z_arg(z), rwm = rw_arg(rw, zm.rows());
    return compute([&] { return m_.boltzmann_logits(zm, rwm); });
  }

  const WorldModel<double>& model() const { return m_; }

 private:
  template <class F>
  py::array compute(F&& f) const {
    Mat<double> out;
    {
      py::gil_scoped_release release;
      out = f();
    }
    return matrix_out(out);
  }
  Mat<double> z_arg(const py::object& z) const {
    const Mat<double> m = matrix_arg(z, "z", m_.config().latent_dim);
    for (Index b = 0; b < m.rows(); ++b)
      if (!(m.row(b).norm() < 1.0)) throw InputError("z row " + std::to_string(b) + " is outside the ball (|z| >= 1)");
    return m;
  }
  Mat<double> a_arg(const py::object& a, Index B) const { return rows_of(matrix_arg(a, "action", m_.config().action_width()), B, "action"); }
  Mat<double> rw_arg(const py::object& rw, Index B) const { return rows_of(matrix_arg(rw, "rw", m_.config().num_charts), B, "rw"); }
  static Mat<double> rows_of(Mat<double> m, Index B, const std::string& name) {
    if (m.rows() != B) throw InputError(name + " has " + std::to_string(m.rows()) + " rows, z has " + std::to_string(B));
    return m;
  }

  WorldModel<double> m_;
};

py::dict check(const Model& model, const py::dict& inputs, const py::dict& outputs, const std::string& dtype, bool stepwise) {
  check::CheckOptions o;
  o.dtype = check::parse_other_dtype(dtype);
  o.stepwise = stepwise;
  const RolloutInputs in = read_rollout_inputs(to_file(inputs, py::dict(), "inputs"), model.model().config(), "inputs");
  const io::File other = to_file(outputs, py::dict(), "outputs");
  check::CheckReport r;
  {
    py::gil_scoped_release release;
    r = check::check_rollout(model.model(), in, other, o);
  }
  py::list rows;
  for (const check::TensorRow& x : r.rows) {
    py::dict d;
    d["name"] = x.name, d["shape"] = x.shape, d["provided"] = x.provided, d["max_abs"] = x.max_abs;
    d["max_scaled"] = x.max_scaled, d["eps_units"] = x.eps_units, d["tolerance"] = x.tolerance;
    d["failing"] = x.failing, d["compared"] = x.compared, d["excluded"] = x.excluded, d["worst_at"] = x.worst_at;
    d["passed"] = x.pass;
    rows.append(d);
  }
  py::list flips;
  for (const check::JumpFlip& f : r.flips) {
    py::dict d;
    d["b"] = f.b, d["t"] = f.t, d["other_jumped"] = f.other_jumped, d["logit_gap"] = f.logit_gap;
    d["logit_rounding"] = f.logit_rounding, d["weight_gap"] = f.weight_gap, d["weight_rounding"] = f.weight_rounding;
    d["within_rounding"] = f.within_rounding;
    flips.append(d);
  }
  py::dict d;
  d["passed"] = r.pass, d["rows"] = rows, d["flips"] = flips, d["report"] = check::format_report(r);
  if (r.first) {
    py::dict f;
    f["step"] = r.first->t, f["operation"] = r.first->operation, f["tensor"] = r.first->tensor, f["at"] = r.first->at;
    f["substep"] = r.first->substep >= 0 ? py::object(py::int_(r.first->substep)) : py::object(py::none());
    f["letter"] = r.first->substep >= 0 ? py::object(py::str(std::string(1, r.first->letter))) : py::object(py::none());
    d["first_departure"] = f;
  } else {
    d["first_departure"] = py::none();
  }
  return d;
}

}  // namespace
}  // namespace cwm::python

PYBIND11_MODULE(cwm, m) {
  using namespace cwm;
  using cwm::python::Model;
  // As the cwm executable does at start-up (core/allocator.hpp): without it a B = 256 rollout in
  // the interpreter maps and faults in fresh pages for every batch temporary, which made
  // model.rollout tens of ms slower than the same rollout in C++ (CPU time, torch-d32, B = 256).
  tune_allocator_for_batches();
  m.doc() = "cwm: the covariant geometric world model's reference-exact oracle (C++), for ports and their tests";
  m.attr("__version__") = CWM_VERSION;
  m.attr("reference_versions") = py::make_tuple(reference_version_name(ReferenceVersion::V1), reference_version_name(ReferenceVersion::V2));
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    }
  });

  m.def("load", [](const std::string& path) { return python::to_dict(io::read(path)); }, py::arg("path"),
        "The tensors of a safetensors file, as {name: ndarray} (validated like every file cwm reads)");
  m.def("metadata", [](const std::string& path) { return io::read(path).metadata; }, py::arg("path"),
        "The __metadata__ of a safetensors file");
  m.def("save",
        [](const std::string& path, const py::dict& tensors, const py::dict& metadata) {
          io::write_atomic(path, python::to_file(tensors, metadata, path));
        },
        py::arg("path"), py::arg("tensors"), py::arg("metadata") = py::dict(),
        "Writes {name: ndarray} (and {str: str} metadata) as safetensors, atomically");
  m.def("schemes",
        [] {
          py::dict d;
          for (const SchemePreset& p : scheme_presets()) d[py::str(p.name)] = py::make_tuple(p.text, p.description);
          return d;
        },
        "The scheme presets: {name: (letters, description)}");

  python::add_simulation_functions(m);

  py::class_<Model>(m, "Model", "A world model of either reference version")
      .def(py::init(&Model::from_state_dict), py::arg("state_dict"), py::arg("config"), py::arg("reference_version") = py::none(),
           "From {PyTorch name: ndarray} and the constructor arguments (dict or JSON text)")
      .def_static("load", &Model::load, py::arg("path"), py::arg("config") = py::none(), py::arg("reference_version") = py::none(),
                  "From a weights file (config from its __metadata__.config unless given)")
      .def_property_readonly("config", &Model::config)
      .def_property_readonly("reference_version", &Model::reference_version)
      .def("rollout", &Model::rollout, py::arg("z0"), py::arg("actions"), py::arg("rw0"), py::arg("noise") = py::none(),
           py::arg("seed") = 0, py::arg("trace") = false,
           "The reference's forward rollout; noise [H, N, B, D] or Philox(seed) draws; trace=True adds the state after "
           "every sub-step as trace.z, trace.p [H, S, B, D]")
      .def("loss", &Model::loss, py::arg("inputs"), py::arg("loss_config") = py::none(), py::arg("seed") = 0,
           "Phase-2 and geodesic-diffusion losses with their gradients, from golden-named inputs")
      .def("potential", &Model::potential, py::arg("z"), py::arg("rw"))
      .def("control", &Model::control, py::arg("z"), py::arg("action"), py::arg("rw"))
      .def("curl", &Model::curl, py::arg("z"), py::arg("action"))
      .def("chart_logits", &Model::chart_logits, py::arg("z"), py::arg("action"), py::arg("rw"))
      .def("momentum_init", &Model::momentum_init, py::arg("z"))
      .def("boltzmann_logits", &Model::boltzmann_logits, py::arg("z"), py::arg("rw"));

  m.def("check", &python::check, py::arg("model"), py::arg("inputs"), py::arg("outputs"), py::arg("dtype") = "float64",
        py::arg("stepwise") = false,
        "cwm check: judge another implementation's rollout outputs against the oracle (see `cwm check --help`)");
}
