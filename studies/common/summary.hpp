// A study's headline numbers: results/<study>/summary.csv with one row per number
// (key, value, description, digits). The paper never types a number itself: cwm_paper_macros
// turns every row into a LaTeX macro (\cwm<Study><Key>, see paper_macros.hpp).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "common/csv.hpp"
#include "common/output_dir.hpp"

namespace cwm::study {

struct SummaryEntry {
  std::string key;          // lower snake case: [a-z][a-z0-9_]*, e.g. "baoab_order"
  std::string value;        // exact text (%.17g for numbers)
  std::string description;  // one line for the reader of the CSV
  int digits = 3;           // significant digits the paper shows
};

class Summary {
 public:
  // Throws cwm::InputError on a malformed or repeated key, or digits outside 1..17.
  void add(const std::string& key, const Cell& value, const std::string& description, int digits = 3);
  const std::vector<SummaryEntry>& entries() const { return entries_; }

  // Writes the entries as a study CSV (provenance header first) to `path`.
  void write(const std::filesystem::path& path, const CsvHeader& header) const;
  // Writes out.path("summary.csv").
  void write(const OutputDir& out, const CsvHeader& header) const;

 private:
  std::vector<SummaryEntry> entries_;
};

// Reads a summary.csv back (the digits column is optional: 3 when absent or empty).
std::vector<SummaryEntry> read_summary(const CsvTable& table);

// Whether `key` is a valid summary key.
bool valid_summary_key(const std::string& key);

}  // namespace cwm::study
