// Whole-file text reads with a one-line error.
#pragma once
#include <fstream>
#include <sstream>
#include <string>

#include "core/types.hpp"

namespace cwm {

inline std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw InputError(path + ": read error");
  return s.str();
}

}  // namespace cwm
