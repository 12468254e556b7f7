#include "common/csv.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/memory_files.hpp"
#include "common/provenance.hpp"
#include "core/types.hpp"

namespace cwm::study {
namespace {

void check_cell_text(const std::string& s, const std::string& what) {
  if (s.find_first_of("\r\n") != std::string::npos)
    throw InputError(what + " '" + s + "' contains a line break, which a study CSV row cannot hold");
}

// A `# key: value` line must stay one line and keep its key recognisable.
void check_meta(const std::string& key, const std::string& value) {
  if (key.empty() || key.find_first_of(":\r\n") != std::string::npos)
    throw InputError("CSV header key '" + key + "' is empty or contains ':' or a line break");
  if (value.find_first_of("\r\n") != std::string::npos)
    throw InputError("CSV header value for '" + key + "' contains a line break");
}

// Splits one line into cells, undoing RFC 4180 quoting; `ok` is false on an unterminated quote.
std::vector<std::string> split_cells(std::string_view line, bool& ok) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  ok = !quoted;
  return out;
}

}  // namespace

CsvHeader make_header(std::string study, std::uint64_t seed, nlohmann::json config) {
  CsvHeader h;
  h.study = std::move(study);
  h.git = git_revision();
  h.version = toolkit_version();
  h.seed = seed;
  h.config = std::move(config);
  return h;
}

std::string format_double(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

bool parse_double(std::string_view text, double& out) {
  if (text == "nan" || text == "-nan" || text == "NaN") {
    out = std::nan("");
    return true;
  }
  if (text == "inf" || text == "+inf") {
    out = INFINITY;
    return true;
  }
  if (text == "-inf") {
    out = -INFINITY;
    return true;
  }
  if (text.empty()) return false;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (*first == '+') ++first;
  const auto r = std::from_chars(first, last, out);
  return r.ec == std::errc() && r.ptr == last;
}

std::string csv_escape(const std::string& text) {
  // A leading '#' would make the row read as a comment line.
  if (text.find_first_of(",\"") == std::string::npos && (text.empty() || text[0] != '#')) return text;
  std::string out = "\"";
  for (char c : text) out += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

Cell::Cell(std::string v) : text_(std::move(v)) { check_cell_text(text_, "CSV cell"); }

CsvWriter::CsvWriter(const std::filesystem::path& path, const CsvHeader& header,
                     std::vector<std::string> columns)
    : path_(path), columns_(std::move(columns)) {
  if (columns_.empty()) throw InputError("CSV " + path_.string() + " needs at least one column");
  // Column names are what gnuplot's column("name") and the paper's tables refer to: plain text.
  for (const auto& c : columns_)
    if (c.empty() || c[0] == '#' || c.find_first_of(",\"\r\n") != std::string::npos)
      throw InputError("CSV column name '" + c + "' is empty, starts with '#' or holds a comma, quote or line break");
  std::vector<std::pair<std::string, std::string>> meta = {
      {"study", header.study},
      {"cwm", header.version},
      {"git", header.git},
      {"seed", std::to_string(header.seed)},
      {"config", header.config.dump()},
  };
  meta.insert(meta.end(), header.extra.begin(), header.extra.end());
  for (const auto& [k, v] : meta) check_meta(k, v);

  memory_ = memory_files::held(path_);
  if (!memory_) {
    file_.open(path_, std::ios::binary | std::ios::trunc);
    if (!file_) throw InputError("cannot write " + path_.string());
  }
  open_ = true;
  for (const auto& [k, v] : meta) out() << "# " << k << ": " << v << '\n';
  for (size_t i = 0; i < columns_.size(); ++i) out() << (i ? "," : "") << columns_[i];
  out() << '\n';
}

CsvWriter::~CsvWriter() {
  try {
    finish();
  } catch (...) {  // silently, as documented: close() is where errors are reported
  }
}

void CsvWriter::row(std::initializer_list<Cell> cells) { row(std::vector<Cell>(cells)); }

void CsvWriter::row(const std::vector<Cell>& cells) {
  if (!open_) throw InputError("CSV " + path_.string() + " was already closed");
  if (cells.size() != columns_.size())
    throw InputError("CSV " + path_.string() + ": a row of " + std::to_string(cells.size()) +
                     " cells for " + std::to_string(columns_.size()) + " columns");
  for (size_t i = 0; i < cells.size(); ++i) out() << (i ? "," : "") << csv_escape(cells[i].text());
  out() << '\n';
}

void CsvWriter::finish() {
  if (!open_) return;
  open_ = false;
  if (memory_) {
    memory_files::put(path_, text_.str());
    return;
  }
  file_.close();
}

void CsvWriter::close() {
  if (!open_) return;
  if (memory_) return finish();
  file_.flush();
  const bool ok = static_cast<bool>(file_);
  finish();
  if (!ok || file_.fail()) throw InputError("writing " + path_.string() + " failed");
}

CsvTable CsvTable::read(const std::filesystem::path& path) {
  std::string held;
  if (memory_files::get(path, held)) return parse(held, path.string());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read " + path.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path.string());
}

CsvTable CsvTable::parse(std::string_view text, const std::string& what) {
  CsvTable t;
  t.what_ = what;
  size_t pos = 0, line_no = 0;
  bool have_header = false;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) continue;
    if (line[0] == '#') {
      std::string_view body = line.substr(1);
      if (!body.empty() && body[0] == ' ') body.remove_prefix(1);
      const size_t colon = body.find(": ");
      if (colon == std::string_view::npos && !body.empty() && body.back() == ':')
        t.meta_.emplace_back(std::string(body.substr(0, body.size() - 1)), "");
      else if (colon == std::string_view::npos)
        t.meta_.emplace_back(std::string(body), "");
      else
        t.meta_.emplace_back(std::string(body.substr(0, colon)), std::string(body.substr(colon + 2)));
      continue;
    }
    bool ok = true;
    std::vector<std::string> cells = split_cells(line, ok);
    if (!ok) throw InputError(what + " line " + std::to_string(line_no) + ": unterminated quote");
    if (!have_header) {
      for (size_t i = 0; i < cells.size(); ++i)
        for (size_t j = 0; j < i; ++j)
          if (cells[i] == cells[j])
            throw InputError(what + ": column '" + cells[i] + "' appears twice in the header");
      t.columns_ = std::move(cells);
      have_header = true;
      continue;
    }
    if (cells.size() != t.columns_.size())
      throw InputError(what + " line " + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                       " cells for " + std::to_string(t.columns_.size()) + " columns");
    t.cells_.push_back(std::move(cells));
  }
  if (!have_header) throw InputError(what + " has no header row");
  return t;
}

bool CsvTable::has_meta(std::string_view key) const {
  for (const auto& [k, v] : meta_)
    if (k == key) return true;
  return false;
}

const std::string& CsvTable::meta(std::string_view key) const {
  for (const auto& [k, v] : meta_)
    if (k == key) return v;
  throw InputError(what_ + " has no '# " + std::string(key) + ":' line");
}

bool CsvTable::has_column(std::string_view name) const {
  for (const auto& c : columns_)
    if (c == name) return true;
  return false;
}

size_t CsvTable::column_index(std::string_view name) const {
  for (size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i] == name) return i;
  throw InputError(what_ + " has no column '" + std::string(name) + "'");
}

const std::string& CsvTable::cell(size_t row, std::string_view column) const {
  return cells_.at(row)[column_index(column)];
}

std::vector<double> CsvTable::numbers(std::string_view column) const {
  const size_t c = column_index(column);
  std::vector<double> out(cells_.size());
  for (size_t r = 0; r < cells_.size(); ++r)
    if (!parse_double(cells_[r][c], out[r]))
      throw InputError(what_ + ": column '" + std::string(column) + "' row " + std::to_string(r + 1) +
                       " holds '" + cells_[r][c] + "', not a number");
  return out;
}

std::vector<std::string> CsvTable::strings(std::string_view column) const {
  const size_t c = column_index(column);
  std::vector<std::string> out;
  out.reserve(cells_.size());
  for (const auto& r : cells_) out.push_back(r[c]);
  return out;
}

CsvTable CsvTable::where(std::string_view column, std::string_view value) const {
  const size_t c = column_index(column);
  double want = 0;
  const bool numeric = parse_double(value, want);
  CsvTable t;
  t.what_ = what_ + " where " + std::string(column) + " = " + std::string(value);
  t.meta_ = meta_;
  t.columns_ = columns_;
  for (const auto& r : cells_) {
    double have = 0;
    const bool match = r[c] == value || (numeric && parse_double(r[c], have) && have == want);
    if (match) t.cells_.push_back(r);
  }
  return t;
}

std::string CsvTable::to_text() const {
  std::string out;
  for (const auto& [k, v] : meta_) out += "# " + k + (v.empty() ? std::string() : ": " + v) + "\n";
  // Appending piecewise (not `"," + s`) also sidesteps a GCC 12 -Wrestrict false positive.
  auto append_row = [&out](const std::vector<std::string>& cells, bool escape) {
    for (size_t i = 0; i < cells.size(); ++i) {
      if (i) out += ',';
      out += escape ? csv_escape(cells[i]) : cells[i];
    }
    out += '\n';
  };
  append_row(columns_, false);
  for (const auto& r : cells_) append_row(r, true);
  return out;
}

}  // namespace cwm::study
