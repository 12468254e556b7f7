#include "io/safetensors.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <span>
#include <string_view>

#include "io/atomic_file.hpp"
#include "io/json_excerpt.hpp"
#include "io/mapped_file.hpp"

namespace cwm::io {

// The format is little-endian; raw bytes are memcpy'd to and from host values.
static_assert(std::endian::native == std::endian::little, "safetensors I/O assumes a little-endian host");

using nlohmann::json;

namespace {

// A name or value quoted and escaped as JSON, so a message stays on one line whatever the
// string holds (invalid UTF-8 is replaced rather than thrown on).
std::string quote(std::string_view s) {
  return json(std::string(s)).dump(-1, ' ', false, json::error_handler_t::replace);
}

// Number of elements of `shape`, or an InputError (prefixed by `context`) for a negative
// dimension or a count that does not fit in int64.
int64_t checked_numel(const std::vector<int64_t>& shape, const std::string& context) {
  int64_t n = 1;
  for (int64_t d : shape) {
    if (d < 0) throw InputError(context + ": negative dimension in shape " + shape_string(shape));
    if (__builtin_mul_overflow(n, d, &n))
      throw InputError(context + ": shape " + shape_string(shape) + " has too many elements");
  }
  return n;
}

// Byte count numel * dtype_size, overflow-checked.
uint64_t checked_bytes(const std::vector<int64_t>& shape, DType dtype, const std::string& context) {
  uint64_t bytes = 0;
  if (__builtin_mul_overflow(static_cast<uint64_t>(checked_numel(shape, context)),
                             static_cast<uint64_t>(dtype_size(dtype)), &bytes))
    throw InputError(context + ": shape " + shape_string(shape) + " is too large");
  return bytes;
}

// Shortest text that reads back as the same double ("0.5", "1e+300", "nan").
std::string number_text(double v) {
  char buf[32];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

bool parse_dtype(std::string_view s, DType& out) {
  for (DType t : {DType::F64, DType::F32, DType::I64, DType::U8, DType::BOOL}) {
    if (s == dtype_name(t)) {
      out = t;
      return true;
    }
  }
  return false;
}

// Offset of the first byte that is not part of well-formed UTF-8 (RFC 3629: no overlong
// forms, no surrogates, nothing above U+10FFFF), or npos. nlohmann only checks the bytes
// inside strings; the whole header is checked so that the rule does not depend on the parser.
size_t first_invalid_utf8(std::string_view s) {
  const auto* u = reinterpret_cast<const unsigned char*>(s.data());
  const size_t n = s.size();
  size_t i = 0;
  while (i < n) {
    const unsigned c = u[i];
    size_t len = 0;
    unsigned lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c < 0x80) {
      ++i;
      continue;
    } else if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;  // overlong
      if (c == 0xED) hi = 0x9F;  // surrogates
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;  // overlong
      if (c == 0xF4) hi = 0x8F;  // above U+10FFFF
    } else {
      return i;
    }
    if (n - i < len) return i;
    if (u[i + 1] < lo || u[i + 1] > hi) return i;
    for (size_t k = 2; k < len; ++k)
      if ((u[i + k] & 0xC0) != 0x80) return i;
    i += len;
  }
  return std::string_view::npos;
}

// Parses the header, rejecting duplicate keys in any object (nlohmann would silently keep the
// last one, so a duplicated tensor name could hide data).
json parse_header_json(std::string_view header, const std::string& what) {
  std::vector<std::set<std::string>> keys_of_open_objects;
  std::string duplicate;
  auto callback = [&](int, json::parse_event_t ev, json& parsed) {
    switch (ev) {
      case json::parse_event_t::object_start: keys_of_open_objects.emplace_back(); break;
      case json::parse_event_t::object_end: keys_of_open_objects.pop_back(); break;
      case json::parse_event_t::key:
        if (!keys_of_open_objects.back().insert(parsed.get<std::string>()).second && duplicate.empty())
          duplicate = parsed.get<std::string>();
        break;
      default: break;
    }
    return true;
  };
  json j;
  try {
    j = json::parse(header.begin(), header.end(), callback);
  } catch (const json::exception& e) {
    throw InputError(what + ": header is not valid JSON: " + e.what());
  }
  if (!duplicate.empty()) throw InputError(what + ": header has duplicate key " + quote(duplicate));
  return j;
}

// A JSON integer that fits in int64 (JSON floats such as 3.0 are not accepted).
bool as_int64(const json& v, int64_t& out) {
  if (v.is_number_unsigned()) {
    const auto u = v.get<uint64_t>();
    if (u > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) return false;
    out = static_cast<int64_t>(u);
    return true;
  }
  if (v.is_number_integer()) {
    out = v.get<int64_t>();
    return true;
  }
  return false;
}

struct Range {
  uint64_t begin, end;
  const std::string* name;
};

// One header entry -> tensor (data not yet copied) and its byte range in the data buffer.
Tensor parse_entry(const std::string& name, const json& e, uint64_t data_size, const std::string& what,
                   Range& range) {
  const std::string ctx = what + ": tensor " + quote(name);
  if (!e.is_object()) throw InputError(ctx + ": entry is not a JSON object");
  for (const auto& [key, value] : e.items()) {
    (void)value;
    if (key != "dtype" && key != "shape" && key != "data_offsets")
      throw InputError(ctx + ": unexpected field " + quote(key));
  }
  for (const char* field : {"dtype", "shape", "data_offsets"})
    if (!e.contains(field)) throw InputError(ctx + ": missing field \"" + field + "\"");

  Tensor t;
  const json& dt = e["dtype"];
  if (!dt.is_string()) throw InputError(ctx + ": \"dtype\" is not a string");
  if (!parse_dtype(dt.get_ref<const std::string&>(), t.dtype))
    throw InputError(ctx + ": unknown dtype " + quote(dt.get_ref<const std::string&>()));

  const json& sh = e["shape"];
  if (!sh.is_array()) throw InputError(ctx + ": \"shape\" is not an array");
  for (const json& d : sh) {
    int64_t v = 0;
    if (!as_int64(d, v)) throw InputError(ctx + ": \"shape\" entries must be integers that fit in int64 (got " + json_excerpt(d) + ")");
    t.shape.push_back(v);
  }
  const uint64_t expected = checked_bytes(t.shape, t.dtype, ctx);

  const json& off = e["data_offsets"];
  if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned())
    throw InputError(ctx + ": \"data_offsets\" must be two non-negative integers (got " + json_excerpt(off) + ")");
  range = {off[0].get<uint64_t>(), off[1].get<uint64_t>(), &name};
  if (range.end < range.begin) throw InputError(ctx + ": data_offsets end < begin (" + json_excerpt(off) + ")");
  if (range.end > data_size)
    throw InputError(ctx + ": data_offsets " + json_excerpt(off) + " exceed the data buffer of " +
                     std::to_string(data_size) + " bytes");
  if (range.end - range.begin != expected)
    throw InputError(ctx + ": data_offsets " + json_excerpt(off) + " span " + std::to_string(range.end - range.begin) +
                     " bytes, but " + dtype_name(t.dtype) + " " + shape_string(t.shape) + " needs " +
                     std::to_string(expected));
  return t;
}

std::map<std::string, std::string> parse_metadata(const json& m, const std::string& what) {
  if (!m.is_object()) throw InputError(what + ": \"__metadata__\" is not a JSON object");
  std::map<std::string, std::string> out;
  for (const auto& [key, value] : m.items()) {
    if (!value.is_string())
      throw InputError(what + ": \"__metadata__\" value of " + quote(key) + " is not a string");
    out.emplace(key, value.get<std::string>());
  }
  return out;
}

// Zero-length ranges hold no bytes and overlap nothing; among the others, sorted by begin,
// each must start at or after the furthest end seen so far.
void check_no_overlap(std::vector<Range> ranges, const std::string& what) {
  std::erase_if(ranges, [](const Range& r) { return r.begin == r.end; });
  std::sort(ranges.begin(), ranges.end(), [](const Range& a, const Range& b) { return a.begin < b.begin; });
  const Range* furthest = nullptr;
  for (const Range& r : ranges) {
    if (furthest && r.begin < furthest->end)
      throw InputError(what + ": tensors " + quote(*furthest->name) + " and " + quote(*r.name) +
                       " have overlapping data ranges");
    if (!furthest || r.end > furthest->end) furthest = &r;
  }
}

template <class T>
void append_values(std::vector<double>& out, const std::vector<std::byte>& bytes) {
  const size_t n = bytes.size() / sizeof(T);
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, bytes.data() + i * sizeof(T), sizeof(T));
    out.push_back(static_cast<double>(v));
  }
}

template <class T>
void store(std::vector<std::byte>& bytes, size_t i, T v) {
  std::memcpy(bytes.data() + i * sizeof(T), &v, sizeof(T));
}

// The tensor's bytes must match its shape before any element is read.
void check_consistent(const Tensor& t, const char* op) {
  const std::string ctx = std::string(op);
  if (t.bytes.size() != checked_bytes(t.shape, t.dtype, ctx))
    throw InputError(ctx + ": " + dtype_name(t.dtype) + " tensor of shape " + shape_string(t.shape) + " holds " +
                     std::to_string(t.bytes.size()) + " bytes");
}

}  // namespace

std::string dtype_name(DType t) {
  switch (t) {
    case DType::F64: return "F64";
    case DType::F32: return "F32";
    case DType::I64: return "I64";
    case DType::U8: return "U8";
    case DType::BOOL: return "BOOL";
  }
  throw InputError("invalid DType value " + std::to_string(static_cast<int>(t)));
}

size_t dtype_size(DType t) {
  switch (t) {
    case DType::F64: return 8;
    case DType::F32: return 4;
    case DType::I64: return 8;
    case DType::U8: return 1;
    case DType::BOOL: return 1;
  }
  throw InputError("invalid DType value " + std::to_string(static_cast<int>(t)));
}

std::string shape_string(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  return s + "]";
}

int64_t Tensor::numel() const { return checked_numel(shape, "tensor"); }

void Tensor::copy_doubles_to(double* out) const {
  check_consistent(*this, "copy_doubles_to");
  switch (dtype) {
    case DType::F64:
      if (!bytes.empty()) std::memcpy(out, bytes.data(), bytes.size());
      return;
    case DType::F32:
      for (size_t i = 0; i < bytes.size() / sizeof(float); ++i) {
        float v;
        std::memcpy(&v, bytes.data() + i * sizeof(float), sizeof(float));
        out[i] = static_cast<double>(v);
      }
      return;
    default: {
      const std::vector<double> v = to_doubles();
      std::copy(v.begin(), v.end(), out);
    }
  }
}

std::vector<double> Tensor::to_doubles() const {
  check_consistent(*this, "to_doubles");
  std::vector<double> out;
  switch (dtype) {
    case DType::F64:
    case DType::F32:
      out.resize(bytes.size() / dtype_size(dtype));
      copy_doubles_to(out.data());
      break;
    case DType::I64: append_values<int64_t>(out, bytes); break;
    case DType::U8: append_values<uint8_t>(out, bytes); break;
    case DType::BOOL:
      out.reserve(bytes.size());
      for (std::byte b : bytes) out.push_back(b != std::byte{0} ? 1.0 : 0.0);
      break;
  }
  return out;
}

std::vector<int64_t> Tensor::to_int64() const {
  check_consistent(*this, "to_int64");
  std::vector<int64_t> out;
  out.reserve(bytes.size() / dtype_size(dtype));
  switch (dtype) {
    case DType::I64:
      for (size_t i = 0; i < bytes.size() / 8; ++i) {
        int64_t v;
        std::memcpy(&v, bytes.data() + i * 8, 8);
        out.push_back(v);
      }
      break;
    case DType::U8:
      for (std::byte b : bytes) out.push_back(std::to_integer<int64_t>(b));
      break;
    case DType::BOOL:
      for (std::byte b : bytes) out.push_back(b != std::byte{0} ? 1 : 0);
      break;
    case DType::F64:
    case DType::F32: throw InputError("to_int64: dtype " + dtype_name(dtype) + " is not an integer dtype");
  }
  return out;
}

namespace {

// Tensor::from_doubles of any contiguous values (from_matrix's come from a matrix, not a vector).
Tensor tensor_of(DType dtype, std::vector<int64_t> shape, std::span<const double> v) {
  const std::string ctx = "from_doubles(" + dtype_name(dtype) + ", " + shape_string(shape) + ")";
  const int64_t n = checked_numel(shape, ctx);
  if (static_cast<int64_t>(v.size()) != n)
    throw InputError(ctx + ": got " + std::to_string(v.size()) + " values for " + std::to_string(n) + " elements");
  std::vector<std::byte> bytes(static_cast<size_t>(n) * dtype_size(dtype));
  // Integer dtypes take only values they represent exactly: a silent truncation of 0.5 or 300
  // would corrupt a file without anyone noticing.
  auto integral_in = [&](size_t i, double lo, double hi) {
    if (!(v[i] >= lo && v[i] <= hi && std::trunc(v[i]) == v[i]))
      throw InputError(ctx + ": value " + number_text(v[i]) + " at index " + std::to_string(i) +
                       " is not representable");
  };
  for (size_t i = 0; i < v.size(); ++i) {
    switch (dtype) {
      case DType::F64: store<double>(bytes, i, v[i]); break;
      case DType::F32: store<float>(bytes, i, static_cast<float>(v[i])); break;
      case DType::I64:
        // 2^63 itself is not an int64; -2^63 is.
        integral_in(i, -9223372036854775808.0, 9223372036854774784.0);
        store<int64_t>(bytes, i, static_cast<int64_t>(v[i]));
        break;
      case DType::U8:
        integral_in(i, 0, 255);
        store<uint8_t>(bytes, i, static_cast<uint8_t>(v[i]));
        break;
      case DType::BOOL:
        integral_in(i, 0, 1);
        store<uint8_t>(bytes, i, static_cast<uint8_t>(v[i]));
        break;
    }
  }
  return Tensor{dtype, std::move(shape), std::move(bytes)};
}

}  // namespace

Tensor Tensor::from_doubles(DType dtype, std::vector<int64_t> shape, const std::vector<double>& v) {
  return tensor_of(dtype, std::move(shape), std::span<const double>(v));
}

Tensor Tensor::from_int64(DType dtype, std::vector<int64_t> shape, const std::vector<int64_t>& v) {
  const std::string ctx = "from_int64(" + dtype_name(dtype) + ", " + shape_string(shape) + ")";
  if (dtype == DType::F64 || dtype == DType::F32)
    throw InputError(ctx + ": " + dtype_name(dtype) + " is not an integer dtype");
  const int64_t n = checked_numel(shape, ctx);
  if (static_cast<int64_t>(v.size()) != n)
    throw InputError(ctx + ": got " + std::to_string(v.size()) + " values for " + std::to_string(n) + " elements");
  Tensor t{dtype, std::move(shape), std::vector<std::byte>(static_cast<size_t>(n) * dtype_size(dtype))};
  const int64_t hi = dtype == DType::U8 ? 255 : 1;
  for (size_t i = 0; i < v.size(); ++i) {
    if (dtype == DType::I64) {
      store<int64_t>(t.bytes, i, v[i]);
      continue;
    }
    if (v[i] < 0 || v[i] > hi)
      throw InputError(ctx + ": value " + std::to_string(v[i]) + " at index " + std::to_string(i) +
                       " is not representable");
    store<uint8_t>(t.bytes, i, static_cast<uint8_t>(v[i]));
  }
  return t;
}

const Tensor& File::at(const std::string& name) const {
  auto it = tensors.find(name);
  if (it == tensors.end())
    throw InputError((source.empty() ? std::string("safetensors") : source) + ": no tensor " + quote(name));
  return it->second;
}

namespace {

// `parse` of any bytes (a vector, or a mapped file's: io::read).
File parse_bytes(std::span<const std::byte> bytes, const std::string& what) {
  if (bytes.size() < 8)
    throw InputError(what + ": file is " + std::to_string(bytes.size()) +
                     " bytes, shorter than the 8-byte header length");
  uint64_t header_len = 0;
  std::memcpy(&header_len, bytes.data(), 8);
  const uint64_t after_len = bytes.size() - 8;
  if (header_len > after_len)
    throw InputError(what + ": header length " + std::to_string(header_len) + " exceeds the " +
                     std::to_string(after_len) + " bytes after the length field");

  const std::string_view header(reinterpret_cast<const char*>(bytes.data() + 8), header_len);
  if (size_t bad = first_invalid_utf8(header); bad != std::string_view::npos)
    throw InputError(what + ": header is not valid UTF-8 (byte " + std::to_string(bad) + " of the header)");
  const json j = parse_header_json(header, what);
  if (!j.is_object()) throw InputError(what + ": header is not a JSON object");

  const std::byte* data = bytes.data() + 8 + header_len;
  const uint64_t data_size = after_len - header_len;

  File f;
  f.source = what;
  std::vector<Range> ranges;
  for (const auto& [name, entry] : j.items()) {
    if (name == "__metadata__") {
      f.metadata = parse_metadata(entry, what);
      continue;
    }
    Range r{};
    auto it = f.tensors.emplace(name, parse_entry(name, entry, data_size, what, r)).first;
    r.name = &it->first;  // the map's key outlives `ranges`, the loop variable does not
    ranges.push_back(r);
  }
  check_no_overlap(ranges, what);

  // Only now, with every range checked against data_size, are the bytes copied.
  for (const Range& r : ranges) {
    Tensor& t = f.tensors.at(*r.name);
    t.bytes.assign(data + r.begin, data + r.end);
    if (t.dtype == DType::BOOL)
      for (std::byte b : t.bytes)
        if (b != std::byte{0} && b != std::byte{1})
          throw InputError(what + ": tensor " + quote(*r.name) + ": BOOL byte " +
                           std::to_string(std::to_integer<int>(b)) + " is neither 0 nor 1");
  }
  return f;
}

}  // namespace

File parse(const std::vector<std::byte>& bytes, const std::string& what) { return parse_bytes(bytes, what); }

// Parsed from the file's mapping (io/mapped_file.hpp), which is dropped on return: the tensors
// hold copies, made straight from the page cache instead of from a read buffer's fresh pages.
File read(const std::string& path) { return parse_bytes(MappedFile::open(path)->bytes(), path); }

std::vector<std::byte> serialize(const File& f) {
  json header = json::object();
  uint64_t offset = 0;
  // std::map iterates in name order, which fixes the data layout (and makes output reproducible).
  for (const auto& [name, t] : f.tensors) {
    const std::string ctx = "serialize: tensor " + quote(name);
    if (name == "__metadata__") throw InputError(ctx + ": the name is reserved for metadata");
    check_consistent(t, ctx.c_str());
    header[name] = {{"dtype", dtype_name(t.dtype)}, {"shape", t.shape}, {"data_offsets", {offset, offset + t.bytes.size()}}};
    offset += t.bytes.size();
  }
  if (!f.metadata.empty()) header["__metadata__"] = f.metadata;

  std::string text;
  try {
    text = header.dump();
  } catch (const json::exception& e) {
    throw InputError(std::string("serialize: a tensor name or metadata string is not valid UTF-8: ") + e.what());
  }
  // Pad with spaces (valid JSON whitespace) so the data buffer starts 8-byte aligned.
  text.append((8 - text.size() % 8) % 8, ' ');

  std::vector<std::byte> out(8 + text.size() + offset);
  const uint64_t n = text.size();
  std::memcpy(out.data(), &n, 8);
  std::memcpy(out.data() + 8, text.data(), text.size());
  std::byte* data = out.data() + 8 + text.size();
  for (const auto& [name, t] : f.tensors) data = std::copy(t.bytes.begin(), t.bytes.end(), data);
  return out;
}

void write_atomic(const std::string& path, const File& f) {
  // Serialize first: an invalid File then fails before any file is created.
  const std::vector<std::byte> bytes = serialize(f);
  write_file_atomic(path, std::span<const std::byte>(bytes));
}

Mat<double> as_matrix(const Tensor& t, const std::string& name, const std::vector<int64_t>& shape) {
  if (t.shape != shape)
    throw InputError("tensor " + quote(name) + " has shape " + shape_string(t.shape) + ", expected " +
                     shape_string(shape));
  if (t.dtype != DType::F64 && t.dtype != DType::F32)
    throw InputError("tensor " + quote(name) + " has dtype " + dtype_name(t.dtype) + ", expected F64 or F32");
  const int64_t rows = shape.empty() ? 1 : shape[0];
  int64_t cols = 1;
  for (size_t i = 1; i < shape.size(); ++i) cols *= shape[i];
  Mat<double> m(rows, cols);  // row-major: the tensor's element order
  t.copy_doubles_to(m.data());
  return m;
}

Tensor from_matrix(const Mat<double>& m, std::vector<int64_t> shape, DType dtype) {
  const std::string ctx = "from_matrix(" + shape_string(shape) + ")";
  const int64_t n = checked_numel(shape, ctx);
  if (n != m.size())
    throw InputError(ctx + ": the " + std::to_string(m.rows()) + "x" + std::to_string(m.cols()) +
                     " matrix has " + std::to_string(m.size()) + " elements, the shape " + std::to_string(n));
  // Mat is row-major, so m.data() is already in the tensor's C order: converted straight from it.
  return tensor_of(dtype, std::move(shape), std::span<const double>(m.data(), size_t(m.size())));
}

}  // namespace cwm::io
