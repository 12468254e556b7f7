#include "common/paper_macros.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "common/summary.hpp"
#include "core/types.hpp"
#include "distributed/communicator.hpp"
#include "io/atomic_file.hpp"

namespace cwm::study {
namespace fs = std::filesystem;
namespace {

const char* const kDigitNames[] = {"Zero", "One", "Two", "Three", "Four", "Five", "Six", "Seven", "Eight", "Nine"};

// "baoab_order" -> "BaoabOrder", "l2_error" -> "LTwoError": a word starts at the beginning, after
// a separator and after a digit.
std::string camel(const std::string& name, const std::string& what) {
  std::string out;
  bool word_start = true;
  for (char c : name) {
    if (c == '_' || c == '-') {
      word_start = true;
    } else if (c >= '0' && c <= '9') {
      out += kDigitNames[c - '0'];
      word_start = true;
    } else if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z')) {
      out += word_start && c >= 'a' && c <= 'z' ? static_cast<char>(c - 'a' + 'A') : c;
      word_start = false;
    } else {
      throw InputError(what + " '" + name + "' holds '" + std::string(1, c) +
                       "'; only letters, digits, '_' and '-' can become a LaTeX macro name");
    }
  }
  if (out.empty()) throw InputError(what + " '" + name + "' gives an empty LaTeX macro name");
  return out;
}

std::string read_file_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return {};
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Writes `text` to `path` only when it differs, so make-style tools see no spurious change.
void write_if_changed(const fs::path& path, const std::string& text, GeneratedFiles& log) {
  if (fs::exists(path) && read_file_text(path) == text) {
    log.unchanged.push_back(path);
    return;
  }
  if (!dist::is_root()) return;  // under MPI only rank 0 writes
  io::write_file_atomic(path.string(), text);
  log.written.push_back(path);
}

// The study directories under `results`, sorted, skipping hidden ones (staging directories).
std::vector<fs::path> study_dirs(const fs::path& results) {
  std::vector<fs::path> dirs;
  std::error_code ec;
  if (!fs::is_directory(results, ec)) return dirs;
  for (const auto& e : fs::directory_iterator(results))
    if (e.is_directory() && e.path().filename().string()[0] != '.') dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  return dirs;
}

std::vector<fs::path> table_csvs(const fs::path& study_dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(study_dir)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.starts_with("table_") && name.ends_with(".csv")) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// results/<study>/table_<name>.csv -> table_<study>_<name>.tex
std::string table_tex_name(const fs::path& csv) {
  const std::string study = csv.parent_path().filename().string();
  const std::string stem = csv.stem().string();  // table_<name>
  return "table_" + study + "_" + stem.substr(6) + ".tex";
}

}  // namespace

std::string macro_name(const std::string& study, const std::string& key) {
  return "cwm" + camel(study, "study name") + camel(key, "summary key");
}

std::string format_number(double v, int digits) {
  digits = std::clamp(digits, 1, 17);
  char buf[64];
  if (v == std::floor(v) && std::fabs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v == 0 ? 0.0 : v);  // no "-0"
    return buf;
  }
  // Round to `digits` first, then choose the notation from the rounded exponent (9.996 -> 10.0).
  std::snprintf(buf, sizeof buf, "%.*e", digits - 1, v);
  const std::string sci = buf;
  const size_t e = sci.find('e');
  const int exponent = std::stoi(sci.substr(e + 1));
  if (exponent >= -3 && exponent <= 4) {
    std::snprintf(buf, sizeof buf, "%.*f", std::max(0, digits - 1 - exponent), v);
    return buf;
  }
  return sci.substr(0, e) + "e" + std::to_string(exponent);
}

std::string latex_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '\\': out += "\\textbackslash{}"; break;
      case '{': out += "\\{"; break;
      case '}': out += "\\}"; break;
      case '$': out += "\\$"; break;
      case '&': out += "\\&"; break;
      case '#': out += "\\#"; break;
      case '^': out += "\\^{}"; break;
      case '_': out += "\\_"; break;
      case '%': out += "\\%"; break;
      case '~': out += "\\textasciitilde{}"; break;
      default: out += c;
    }
  }
  return out;
}

std::string latex_value(const std::string& text, int digits) {
  double v = 0;
  if (!parse_double(text, v)) return latex_escape(text);
  if (std::isnan(v)) return "\\ensuremath{\\mathrm{NaN}}";
  if (std::isinf(v)) return v > 0 ? "\\ensuremath{\\infty}" : "\\ensuremath{-\\infty}";
  return "\\cwmnum{" + format_number(v, digits) + "}";
}

std::string table_latex(const CsvTable& t, int digits) {
  if (t.has_meta("digits")) {
    double d = 0;
    if (!parse_double(t.meta("digits"), d) || d < 1 || d > 17 || d != std::floor(d))
      throw InputError("table '# digits:' line holds '" + t.meta("digits") + "', not an integer in 1..17");
    digits = static_cast<int>(d);
  }
  std::vector<bool> numeric(t.columns().size(), t.rows() > 0);
  for (size_t r = 0; r < t.rows(); ++r)
    for (size_t c = 0; c < t.columns().size(); ++c) {
      double v = 0;
      if (!parse_double(t.row(r)[c], v)) numeric[c] = false;
    }
  std::string out = "\\begin{tabular}{";
  for (bool n : numeric) out += n ? 'r' : 'l';
  out += "}\n\\toprule\n";
  for (size_t c = 0; c < t.columns().size(); ++c) {
    if (c) out += " & ";
    out += latex_escape(t.columns()[c]);
  }
  out += " \\\\\n\\midrule\n";
  for (size_t r = 0; r < t.rows(); ++r) {
    for (size_t c = 0; c < t.columns().size(); ++c) {
      if (c) out += " & ";
      out += numeric[c] ? latex_value(t.row(r)[c], digits) : latex_escape(t.row(r)[c]);
    }
    out += " \\\\\n";
  }
  out += "\\bottomrule\n\\end{tabular}\n";
  return out;
}

std::string macros_tex(const fs::path& results) {
  std::ostringstream out;
  out << "% Generated by cwm_paper_macros from results/*/summary.csv: do not edit. Re-run the\n"
      << "% studies, then build the `paper` target. One macro per summary row, \\cwm<Study><Key>.\n"
      << "\\providecommand{\\cwmnum}[1]{\\ifdefined\\num\\num{#1}\\else#1\\fi}\n";
  std::set<std::string> names;
  auto define = [&](const std::string& name, const std::string& body, const fs::path& source) {
    if (!names.insert(name).second)
      throw InputError("two summary keys give the LaTeX macro \\" + name + " (second in " + source.string() + ")");
    out << "\\newcommand{\\" << name << "}{" << body << "}\n";
  };
  int studies = 0;
  for (const auto& dir : study_dirs(results)) {
    const fs::path csv = dir / "summary.csv";
    if (!fs::exists(csv)) continue;
    ++studies;
    const std::string study = dir.filename().string();
    const CsvTable t = CsvTable::read(csv);
    const std::string git = t.has_meta("git") ? t.meta("git") : "unknown";
    out << "\n% " << study << " (results/" << study << "/summary.csv, git " << git
        << (t.has_meta("seed") ? ", seed " + t.meta("seed") : std::string()) << ")\n";
    // The revision that produced the numbers, for the section's provenance sentence.
    const std::string short_git = git.size() > 12 && git != "unknown"
                                      ? git.substr(0, 12) + (git.ends_with("-dirty") ? "-dirty" : "")
                                      : git;
    define(macro_name(study, "revision"), "\\texttt{" + latex_escape(short_git) + "}", csv);
    for (const auto& e : read_summary(t)) {
      out << "% " << e.key << ": " << e.description << "\n";
      define(macro_name(study, e.key), latex_value(e.value, e.digits), csv);
    }
  }
  // How many studies the paper reports on (the abstract counts them), only once one has run.
  if (studies > 0) {
    out << "\n% studies with results (results/*/summary.csv)\n";
    define("cwmStudyCount", "\\cwmnum{" + std::to_string(studies) + "}", results);
  }
  return out.str();
}

GeneratedFiles generate_paper_files(const fs::path& results, const fs::path& out) {
  GeneratedFiles log;
  fs::create_directories(out);
  const std::string macros = macros_tex(results);
  std::map<std::string, std::string> tables;
  for (const auto& dir : study_dirs(results))
    for (const auto& csv : table_csvs(dir)) {
      const std::string name = table_tex_name(csv);
      camel(name.substr(0, name.size() - 4), "table name");  // same character rules as keys
      tables[name] = "% Generated by cwm_paper_macros from results/" + dir.filename().string() + "/" +
                     csv.filename().string() + ": do not edit.\n" + table_latex(CsvTable::read(csv));
    }
  write_if_changed(out / "macros.tex", macros, log);
  for (const auto& [name, text] : tables) write_if_changed(out / name, text, log);
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    if (name.starts_with("table_") && name.ends_with(".tex") && !tables.contains(name)) log.removed.push_back(e.path());
  }
  for (const auto& p : log.removed) fs::remove(p);  // not while iterating the directory
  return log;
}

}  // namespace cwm::study
