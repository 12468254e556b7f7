// A reference solution run, as `cwm reference` and `cwm.reference` do it: the continuous model
// (`stated` or `hamiltonian`, T_c = 0) on a field spec, from an initial state, to t_end by one of
// the adaptive solvers of solvers.hpp, returned as the tensors and metadata the CLI writes.
//
// As simulate.hpp: prepare_reference() validates, reads the state and builds the field (not
// thread-safe: it installs the `world-model` factory); run_reference() solves.
#pragma once
#include <memory>
#include <optional>
#include <string>

#include "integrators/fields/field.hpp"
#include "integrators/reference/continuous_model.hpp"
#include "io/safetensors.hpp"

namespace cwm::reference {

struct ReferenceOptions {
  std::string model, solver, field, weights, metric = "poincare", reference_version;
  double gamma = 0.0, beta_curl = 1.0, t_end = 0, rtol = 1e-10, atol = 1e-10;
  // The initial state z, p [B, D]: the file `init`, or init_tensors (named `init` in messages).
  std::string init;
  std::optional<io::File> init_tensors;
};

struct ReferenceRun {
  ReferenceOptions options;
  ModelKind kind = ModelKind::stated;
  MetricKind metric = MetricKind::poincare;
  std::unique_ptr<Field<double>> field;
  Mat<double> z, p;
};

ReferenceRun prepare_reference(ReferenceOptions o);

// The tensors z, p [B, D] at t_end and the metadata `cwm reference --out` writes.
io::File run_reference(const ReferenceRun& r);

}  // namespace cwm::reference
