#include "common/results_readme.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "common/csv.hpp"
#include "common/model_outputs.hpp"
#include "common/paper_macros.hpp"
#include "common/summary.hpp"
#include "core/types.hpp"
#include "distributed/communicator.hpp"
#include "io/atomic_file.hpp"
#include "io/text_file.hpp"

namespace cwm::study {
namespace fs = std::filesystem;

std::string markdown_value(const std::string& text, int digits) {
  double v = 0;
  if (!parse_double(text, v)) return text;
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "∞" : "−∞";
  return format_number(v, digits);
}

namespace {

const std::string kPerModel = "{{per-model}}";

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

// The template with every {{per-model}} line repeated per listed model.
std::string expand_per_model_lines(const std::string& text, const fs::path& results) {
  if (text.find(kPerModel) == std::string::npos) return text;
  const std::vector<std::string> names = listed_model_names(results / "model" / "models.json");
  std::string out;
  for (size_t pos = 0; pos < text.size();) {
    const size_t end = std::min(text.find('\n', pos), text.size());
    const std::string line = text.substr(pos, end - pos), nl = end < text.size() ? "\n" : "";
    pos = end + 1;
    if (line.rfind(kPerModel, 0) != 0) {
      out += line + nl;
      continue;
    }
    const std::string body = line.substr(kPerModel.size());
    for (const std::string& name : names) {
      StudyModel m;
      m.name = name;
      const std::string suffix = model_suffix(m);
      out += replace_all(replace_all(replace_all(body, "{{model}}", name), "@}}", suffix + "}}"), "@:", suffix + ":") + nl;
    }
  }
  return out;
}

}  // namespace

std::string expand_results_readme(const std::string& template_text, const fs::path& results) {
  const std::string text = expand_per_model_lines(template_text, results);
  std::map<std::string, std::map<std::string, SummaryEntry>> studies;  // loaded on first use
  auto entry = [&](const std::string& study, const std::string& key, const std::string& ph) -> const SummaryEntry& {
    auto it = studies.find(study);
    if (it == studies.end()) {
      const fs::path csv = results / study / "summary.csv";
      if (!fs::exists(csv)) throw InputError("README placeholder " + ph + ": no " + csv.string());
      auto& m = studies[study];
      for (auto& e : read_summary(CsvTable::read(csv))) m[e.key] = e;
      it = studies.find(study);
    }
    const auto k = it->second.find(key);
    if (k == it->second.end()) throw InputError("README placeholder " + ph + ": results/" + study + "/summary.csv has no key " + key);
    return k->second;
  };
  std::string out;
  size_t pos = 0;
  while (true) {
    const size_t open = text.find("{{", pos);
    if (open == std::string::npos) break;
    const size_t close = text.find("}}", open);
    const size_t line = std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(open), '\n') + 1;
    if (close == std::string::npos) throw InputError("README template line " + std::to_string(line) + ": unterminated {{");
    const std::string ph = text.substr(open, close + 2 - open), body = text.substr(open + 2, close - open - 2);
    const size_t dot = body.find('.'), colon = body.find(':');
    if (dot == std::string::npos || dot == 0 || dot + 1 >= std::min(colon, body.size()))
      throw InputError("README template line " + std::to_string(line) + ": " + ph + " is not {{study.key}}");
    const std::string study = body.substr(0, dot), key = body.substr(dot + 1, colon == std::string::npos ? std::string::npos : colon - dot - 1);
    const SummaryEntry& e = entry(study, key, ph);
    int digits = e.digits;
    if (colon != std::string::npos) {
      double d = 0;
      if (!parse_double(body.substr(colon + 1), d) || d < 1 || d > 17 || d != std::floor(d))
        throw InputError("README template line " + std::to_string(line) + ": " + ph + ": digits must be an integer in 1..17");
      digits = static_cast<int>(d);
    }
    out += text.substr(pos, open - pos);
    out += markdown_value(e.value, digits);
    pos = close + 2;
  }
  out += text.substr(pos);
  return out;
}

bool write_results_readme(const fs::path& templ, const fs::path& results, const fs::path& out) {
  const std::string text = expand_results_readme(read_text_file(templ.string()), results);
  if (fs::exists(out) && read_text_file(out.string()) == text) return false;
  if (!dist::is_root()) return false;  // under MPI only rank 0 writes
  io::write_file_atomic(out.string(), text);
  return true;
}

}  // namespace cwm::study
