// cwm.simulate / cwm.reference (simulation_bindings.hpp). Options have the CLI's names with '_'
// for '-' and the CLI's defaults; `init` is a file path or {"z": [B, D], "p": [B, D]} arrays
// (validated as the file would be, named "init" in messages). The result is the file the CLI
// writes as {name: ndarray} plus "metadata": {str: str}. The field is built with the GIL held
// (the field registry is not thread-safe); the integration runs without it.
#include "python/simulation_bindings.hpp"

#include <pybind11/stl.h>

#include "integrators/reference/reference_run.hpp"
#include "runs/simulate.hpp"
#include "python/numpy_tensors.hpp"

namespace py = pybind11;

namespace cwm::python {
namespace {

// `init` as the library takes it: a path (read there) or arrays under the name "init".
void set_init(const py::object& init, std::string& path, std::optional<io::File>& tensors) {
  if (init.is_none()) return;
  if (py::isinstance<py::str>(init)) {
    path = init.cast<std::string>();
    return;
  }
  if (!py::isinstance<py::dict>(init)) throw InputError("init: expected a path or {\"z\": array, \"p\": array}");
  path = "init";
  tensors = to_file(init.cast<py::dict>(), py::dict(), "init");
}

py::dict result(const io::File& out) {
  py::dict d = to_dict(out);
  d["metadata"] = out.metadata;
  return d;
}

py::dict simulate(const std::string& scheme, const std::string& field, double dt, long steps, long particles,
                  const py::object& init, const std::string& rotation, const std::string& drift, const std::string& kick,
                  const std::string& metric, const std::string& metric_factors, const std::string& weights,
                  const std::string& reference_version, int dim, double gamma, double temperature, double beta_curl,
                  double min_length, long burn_in, uint64_t seed, const std::string& noise) {
  SimulateOptions o;
  o.scheme = scheme, o.field = field, o.dt = dt, o.steps = steps, o.particles = particles;
  o.rotation = rotation, o.drift = drift, o.kick = kick, o.metric = metric, o.factors = metric_factors;
  o.weights = weights, o.reference_version = reference_version, o.dim = dim;
  o.gamma = gamma, o.temperature = temperature, o.beta_curl = beta_curl, o.min_length = min_length;
  o.burn_in = burn_in, o.seed = seed, o.noise = noise;
  set_init(init, o.init, o.init_tensors);
  Simulation s = prepare_simulation(std::move(o));
  if (!s.note.empty() && PyErr_WarnEx(PyExc_UserWarning, s.note.c_str(), 1) < 0) throw py::error_already_set();
  io::File out;
  {
    py::gil_scoped_release release;
    out = run_simulation(s);
  }
  return result(out);
}

py::dict reference_solution(const std::string& model, const std::string& solver, const std::string& field, double t_end,
                            const py::object& init, const std::string& weights, const std::string& reference_version,
                            const std::string& metric, double gamma, double beta_curl, double rtol, double atol) {
  reference::ReferenceOptions o;
  o.model = model, o.solver = solver, o.field = field, o.t_end = t_end, o.weights = weights;
  o.reference_version = reference_version, o.metric = metric, o.gamma = gamma, o.beta_curl = beta_curl;
  o.rtol = rtol, o.atol = atol;
  set_init(init, o.init, o.init_tensors);
  if (o.init.empty()) throw InputError("init: the initial state is required (a path or {\"z\": array, \"p\": array})");
  const reference::ReferenceRun r = reference::prepare_reference(std::move(o));
  io::File out;
  {
    py::gil_scoped_release release;
    out = reference::run_reference(r);
  }
  return result(out);
}

}  // namespace

void add_simulation_functions(py::module_& m) {
  m.def("simulate", &simulate, py::arg("scheme"), py::arg("field"), py::arg("dt"), py::arg("steps"),
        py::arg("particles") = 0, py::arg("init") = py::none(), py::arg("rotation") = "", py::arg("drift") = "",
        py::arg("kick") = "", py::arg("metric") = "poincare", py::arg("metric_factors") = "", py::arg("weights") = "",
        py::arg("reference_version") = "", py::arg("dim") = 0, py::arg("gamma") = 1.0, py::arg("temperature") = 0.1,
        py::arg("beta_curl") = 1.0, py::arg("min_length") = 0.0, py::arg("burn_in") = 0, py::arg("seed") = 0,
        py::arg("noise") = "philox",
        "cwm simulate: integrate particles with a splitting scheme in a field; returns z, p [B, D], mean_z2, "
        "mean_p2 [D] and metadata (empty strings: the CLI's defaults)");
  m.def("reference", &reference_solution, py::arg("model"), py::arg("solver"), py::arg("field"), py::arg("t_end"),
        py::arg("init"), py::arg("weights") = "", py::arg("reference_version") = "", py::arg("metric") = "poincare",
        py::arg("gamma") = 0.0, py::arg("beta_curl") = 1.0, py::arg("rtol") = 1e-10, py::arg("atol") = 1e-10,
        "cwm reference: the continuous model's solution at t_end by an adaptive ODE solver; returns z, p [B, D] "
        "and metadata");
}

}  // namespace cwm::python
