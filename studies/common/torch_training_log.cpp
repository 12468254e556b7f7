#include "common/torch_training_log.hpp"

#include <fstream>
#include <regex>
#include <string>

#include "core/types.hpp"

namespace cwm::study {

TorchTrainingLog read_torch_training_log(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read the PyTorch training log " + path.string());
  static const std::string num = R"(([-+0-9.eE]+|nan|inf))";
  static const std::regex curl_line(R"(^\s*step\s+(\d+)\s+\|T\|_F median )" + num + " max " + num +
                                    R"(\s+\(\d+ s\)\s*$)");
  static const std::regex loss_line(R"(^\s*step\s+(\d+)\s+loss\s+)" + num + R"(\s*$)");
  static const std::regex blank(R"(^\s*$)");
  TorchTrainingLog log;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    std::smatch m;
    auto value = [&](int i) {
      try {
        return std::stod(m[i].str());
      } catch (const std::exception&) {
        throw InputError(path.string() + " line " + std::to_string(n) + ": \"" + m[i].str() + "\" is not a number");
      }
    };
    if (std::regex_match(line, m, curl_line)) {
      log.curl.push_back({std::stol(m[1].str()), value(2), value(3)});
    } else if (std::regex_match(line, m, loss_line)) {
      log.loss.push_back({std::stol(m[1].str()), value(2)});
    } else if (!std::regex_match(line, blank)) {
      throw InputError(path.string() + " line " + std::to_string(n) + " is neither a |T| nor a loss line: \"" + line + "\"");
    }
  }
  if (log.curl.empty()) throw InputError(path.string() + " has no |T| lines");
  return log;
}

}  // namespace cwm::study
