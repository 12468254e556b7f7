// cwm.simulate and cwm.reference (simulation_bindings.cpp): `cwm simulate` and `cwm reference`
// in Python, running the same library code (integrators/simulate.hpp, reference/reference_run.hpp).
#pragma once
#include <pybind11/pybind11.h>

namespace cwm::python {

void add_simulation_functions(pybind11::module_& m);

}  // namespace cwm::python
