// safetensors files: an 8-byte little-endian header length, a UTF-8 JSON header mapping each
// tensor name to {dtype, shape, data_offsets}, and optionally "__metadata__" (string -> string),
// then the raw little-endian data. Reading validates everything before touching the data
// (truncation, offsets out of range or overlapping, header larger than the file, non-UTF-8
// header, shape/byte-count mismatch) and throws cwm::InputError with a one-line message.
#pragma once
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace cwm::io {

enum class DType { F64, F32, I64, U8, BOOL };

std::string dtype_name(DType t);
size_t dtype_size(DType t);

struct Tensor {
  DType dtype = DType::F64;
  std::vector<int64_t> shape;
  std::vector<std::byte> bytes;  // little-endian raw data, numel * dtype_size bytes

  int64_t numel() const;
  // Values converted to double (any dtype) / int64 (integer and bool dtypes only).
  std::vector<double> to_doubles() const;
  // The values as doubles into `out` (numel() of them): one pass, no temporary (F64: a memcpy).
  void copy_doubles_to(double* out) const;
  std::vector<int64_t> to_int64() const;

  static Tensor from_doubles(DType dtype, std::vector<int64_t> shape, const std::vector<double>& v);
  static Tensor from_int64(DType dtype, std::vector<int64_t> shape, const std::vector<int64_t>& v);
};

struct File {
  std::map<std::string, Tensor> tensors;
  std::map<std::string, std::string> metadata;
  std::string source;  // where it was read from (`parse`'s `what`), for error messages

  bool has(const std::string& name) const { return tensors.count(name) != 0; }
  // The tensor or an InputError naming it and the file.
  const Tensor& at(const std::string& name) const;
};

File read(const std::string& path);
File parse(const std::vector<std::byte>& bytes, const std::string& what);
std::vector<std::byte> serialize(const File& f);
// Writes to a temporary file beside `path` and renames it: never a partial output.
void write_atomic(const std::string& path, const File& f);

// Tensor <-> matrix conversion. `as_matrix` checks the shape equals `shape` exactly (the message
// names the tensor, the expected and the actual shape) and returns the data as rows x cols where
// rows = shape[0] (1 for a scalar) and cols = the product of the remaining dimensions.
Mat<double> as_matrix(const Tensor& t, const std::string& name, const std::vector<int64_t>& shape);
Tensor from_matrix(const Mat<double>& m, std::vector<int64_t> shape, DType dtype = DType::F64);

std::string shape_string(const std::vector<int64_t>& shape);

}  // namespace cwm::io
