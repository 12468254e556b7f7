// A JSON value as the parsers quote it in a one-line error message.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

namespace cwm::io {

// A scalar in full (a string quoted and escaped, invalid UTF-8 replaced); an array of at most
// eight scalars in full ("[0, 8]"); any other array or object only by its size. nlohmann's dump()
// recurses once per level of nesting, so dumping a value nested 10^5 deep -- 200 KB of brackets
// in a config or a safetensors header -- overflowed the stack (tests/fuzz/regressions/); and a
// message line should not repeat a megabyte of its input either.
inline std::string json_excerpt(const nlohmann::json& v) {
  const auto text = [](const nlohmann::json& x) {
    return x.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  };
  if (v.is_object()) return "an object of size " + std::to_string(v.size());
  if (v.is_array()) {
    bool flat = v.size() <= 8;
    for (const auto& e : v) flat = flat && e.is_primitive();
    if (!flat) return "an array of size " + std::to_string(v.size());
  }
  return text(v);
}

// Whether `v` nests at most `levels` containers deep (stops looking below that: bounded recursion).
inline bool json_shallow(const nlohmann::json& v, int levels) {
  if (!v.is_structured()) return true;
  if (levels == 0) return false;
  for (const auto& e : v)
    if (!json_shallow(e, levels - 1)) return false;
  return true;
}

// A value read from a file (a checkpoint's recorded options) quoted in full when it is shallow
// (at most four levels, as the toolkit's own records are), else as json_excerpt does.
inline std::string json_quote(const nlohmann::json& v) {
  return json_shallow(v, 4) ? v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) : json_excerpt(v);
}

}  // namespace cwm::io
