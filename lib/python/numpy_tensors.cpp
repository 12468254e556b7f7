// numpy <-> io::Tensor (numpy_tensors.hpp).
#include "python/numpy_tensors.hpp"

#include <cstring>

#include "core/types.hpp"

namespace cwm::python {

namespace {

io::DType dtype_of(const py::dtype& d, const std::string& name) {
  if (d.is(py::dtype::of<double>())) return io::DType::F64;
  if (d.is(py::dtype::of<float>())) return io::DType::F32;
  if (d.is(py::dtype::of<int64_t>())) return io::DType::I64;
  if (d.is(py::dtype::of<uint8_t>())) return io::DType::U8;
  if (d.is(py::dtype::of<bool>())) return io::DType::BOOL;
  throw InputError(name + ": unsupported dtype " + d.attr("name").cast<std::string>() + " (float64, float32, int64, uint8 or bool)");
}

py::dtype numpy_dtype(io::DType t) {
  switch (t) {
    case io::DType::F64: return py::dtype::of<double>();
    case io::DType::F32: return py::dtype::of<float>();
    case io::DType::I64: return py::dtype::of<int64_t>();
    case io::DType::U8: return py::dtype::of<uint8_t>();
    case io::DType::BOOL: return py::dtype::of<bool>();
  }
  throw std::logic_error("unknown dtype");
}

}  // namespace

io::Tensor to_tensor(const py::handle& obj, const std::string& name) {
  if (!py::isinstance<py::array>(obj)) throw InputError(name + ": expected a numpy array, got " + std::string(py::str(obj.get_type())));
  const py::array a = py::array::ensure(obj, py::array::c_style);
  if (!a) throw InputError(name + ": cannot be made a C-contiguous array");
  io::Tensor t;
  t.dtype = dtype_of(a.dtype(), name);
  for (py::ssize_t i = 0; i < a.ndim(); ++i) t.shape.push_back(static_cast<int64_t>(a.shape(i)));
  t.bytes.resize(static_cast<size_t>(a.nbytes()));
  if (a.nbytes() > 0) std::memcpy(t.bytes.data(), a.data(), static_cast<size_t>(a.nbytes()));
  return t;
}

py::array to_array(const io::Tensor& t) {
  std::vector<py::ssize_t> shape(t.shape.begin(), t.shape.end());
  py::array a(numpy_dtype(t.dtype), shape);
  if (!t.bytes.empty()) std::memcpy(a.mutable_data(), t.bytes.data(), t.bytes.size());
  return a;
}

py::array adopt_matrix(Mat<double>&& m, const std::vector<int64_t>& shape) {
  auto* owned = new Mat<double>(std::move(m));
  py::capsule owner(owned, [](void* p) { delete static_cast<Mat<double>*>(p); });
  return py::array(py::dtype::of<double>(), std::vector<py::ssize_t>(shape.begin(), shape.end()), owned->data(), owner);
}

io::File to_file(const py::dict& tensors, const py::dict& metadata, const std::string& what) {
  io::File f;
  f.source = what;
  for (const auto& [k, v] : tensors) {
    if (!py::isinstance<py::str>(k)) throw InputError(what + ": tensor names must be strings");
    const std::string name = k.cast<std::string>();
    f.tensors[name] = to_tensor(v, name);
  }
  for (const auto& [k, v] : metadata) {
    if (!py::isinstance<py::str>(k) || !py::isinstance<py::str>(v)) throw InputError(what + ": metadata must map str to str");
    f.metadata[k.cast<std::string>()] = v.cast<std::string>();
  }
  return f;
}

py::dict to_dict(const io::File& f) {
  py::dict d;
  for (const auto& [name, t] : f.tensors) d[py::str(name)] = to_array(t);
  return d;
}

}  // namespace cwm::python
