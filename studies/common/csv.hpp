// The studies' CSV format: a few `# key: value` provenance lines, one header row, one row per
// measurement. Numbers are written with %.17g so reading a file back gives the same doubles
// bit for bit; nothing in a file depends on the time or the machine, so re-running a study with
// the same seeds reproduces its CSVs byte for byte. gnuplot reads these files directly
// (`set datafile separator ','`, comments '#', columns by header name).
#pragma once
#include <concepts>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace cwm::study {

// The commented lines at the top of every study CSV, in this order:
//   # study: <study>        # cwm: <toolkit version>   # git: <revision>
//   # seed: <seed>          # config: <json, one line>  # <key>: <value> for each extra
struct CsvHeader {
  std::string study;
  std::string git;       // git_revision() unless a test says otherwise
  std::string version;   // toolkit_version()
  std::uint64_t seed = 0;
  nlohmann::json config = nlohmann::json::object();
  std::vector<std::pair<std::string, std::string>> extra;
};

// A header for `study` with the current revision and version filled in.
CsvHeader make_header(std::string study, std::uint64_t seed,
                      nlohmann::json config = nlohmann::json::object());

// Exact text of a double: %.17g, with nan/inf spelled "nan", "inf", "-inf" on every platform.
std::string format_double(double v);

// One CSV cell, formatted when it is made. Text holding ',' or '"' is written quoted
// (RFC 4180: "a, ""b""") and read back unquoted; keep such text out of columns gnuplot plots
// or filters on. Line breaks are rejected: every row is one line.
class Cell {
 public:
  Cell(double v) : text_(format_double(v)) {}
  Cell(float v) : text_(format_double(v)) {}
  template <std::integral I>
    requires(!std::same_as<I, bool> && !std::same_as<I, char>)
  Cell(I v) : text_(std::to_string(v)) {}
  Cell(bool v) : text_(v ? "true" : "false") {}
  Cell(std::string v);
  Cell(const char* v) : Cell(std::string(v)) {}
  Cell(std::string_view v) : Cell(std::string(v)) {}
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

// Writes one study CSV. Rows must have exactly one cell per column. close() flushes and throws
// on an I/O error; the destructor closes silently if close() was not called. A path inside an
// in-memory OutputDir (an MPI rank other than 0, memory_files.hpp) is written to memory: the
// text is stored there on close.
class CsvWriter {
 public:
  CsvWriter(const std::filesystem::path& path, const CsvHeader& header,
            std::vector<std::string> columns);
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  ~CsvWriter();

  void row(std::initializer_list<Cell> cells);
  void row(const std::vector<Cell>& cells);
  void close();
  const std::filesystem::path& path() const { return path_; }
  const std::vector<std::string>& columns() const { return columns_; }

 private:
  std::ostream& out() { return memory_ ? static_cast<std::ostream&>(text_) : file_; }
  void finish();  // closes the file, or stores the text

  std::filesystem::path path_;
  std::vector<std::string> columns_;
  bool memory_ = false, open_ = false;
  std::ofstream file_;
  std::ostringstream text_;
};

// A study CSV read back: the `# key: value` lines, the header row and the cells as text.
class CsvTable {
 public:
  // Reads `path` (from memory if CsvWriter wrote it there, memory_files.hpp); throws
  // cwm::InputError naming the file and line on a malformed file (no header row, a row of the
  // wrong width, duplicate column names).
  static CsvTable read(const std::filesystem::path& path);
  // Parses CSV text (what read() does after loading the file); `what` names it in errors.
  static CsvTable parse(std::string_view text, const std::string& what);

  // The `# key: value` lines in file order (a comment without ": " is kept with an empty value).
  const std::vector<std::pair<std::string, std::string>>& meta() const { return meta_; }
  // The value of the first `# key:` line; throws cwm::InputError if there is none.
  const std::string& meta(std::string_view key) const;
  bool has_meta(std::string_view key) const;

  const std::vector<std::string>& columns() const { return columns_; }
  bool has_column(std::string_view name) const;
  size_t column_index(std::string_view name) const;  // throws cwm::InputError if absent
  size_t rows() const { return cells_.size(); }

  const std::string& cell(size_t row, std::string_view column) const;
  const std::vector<std::string>& row(size_t r) const { return cells_.at(r); }
  // The column parsed as doubles (exactly the values written); throws on a non-number.
  std::vector<double> numbers(std::string_view column) const;
  std::vector<std::string> strings(std::string_view column) const;
  // The rows whose `column` holds exactly `value` (same text, or the same number).
  CsvTable where(std::string_view column, std::string_view value) const;

  // The table written back as CSV text: meta lines, header, rows (cells copied verbatim).
  std::string to_text() const;

 private:
  std::string what_;
  std::vector<std::pair<std::string, std::string>> meta_;
  std::vector<std::string> columns_;
  std::vector<std::vector<std::string>> cells_;
};

// The cell as it appears in the file: quoted when it holds ',' or '"'.
std::string csv_escape(const std::string& text);

// Parses a CSV cell as a double: the whole text must be a number (or nan/inf).
bool parse_double(std::string_view text, double& out);

}  // namespace cwm::study
