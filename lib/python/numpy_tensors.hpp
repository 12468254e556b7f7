// numpy arrays <-> the safetensors tensors of lib/io, so that the Python module's inputs go
// through exactly the validation the CLI's files do (same checks, same one-line messages).
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "core/types.hpp"
#include "io/safetensors.hpp"

namespace cwm::python {

namespace py = pybind11;

// float64, float32, int64, uint8 and bool arrays keep their dtype; any other dtype is an
// InputError naming `name`. Non-contiguous arrays are made C-contiguous (one copy).
io::Tensor to_tensor(const py::handle& array, const std::string& name);
py::array to_array(const io::Tensor& t);

// A float64 array of `shape` that takes over m's storage (no copy; the array owns the matrix).
// Mat is row-major, so its storage is the tensor in C order.
py::array adopt_matrix(Mat<double>&& m, const std::vector<int64_t>& shape);

// {name: array} <-> io::File (metadata: {str: str}).
io::File to_file(const py::dict& tensors, const py::dict& metadata, const std::string& what);
py::dict to_dict(const io::File& f);

}  // namespace cwm::python
