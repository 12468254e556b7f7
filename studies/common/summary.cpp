#include "common/summary.hpp"

#include "core/types.hpp"

namespace cwm::study {

bool valid_summary_key(const std::string& key) {
  if (key.empty() || key[0] < 'a' || key[0] > 'z' || key.back() == '_') return false;
  for (char c : key)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return key.find("__") == std::string::npos;
}

void Summary::add(const std::string& key, const Cell& value, const std::string& description, int digits) {
  if (!valid_summary_key(key))
    throw InputError("summary key '" + key + "' must be lower snake case ([a-z][a-z0-9_]*, no '__')");
  if (digits < 1 || digits > 17)
    throw InputError("summary key '" + key + "': digits " + std::to_string(digits) + " is outside 1..17");
  for (const auto& e : entries_)
    if (e.key == key) throw InputError("summary key '" + key + "' was added twice");
  entries_.push_back({key, value.text(), Cell(description).text(), digits});
}

void Summary::write(const std::filesystem::path& path, const CsvHeader& header) const {
  CsvWriter w(path, header, {"key", "value", "description", "digits"});
  for (const auto& e : entries_) w.row({e.key, e.value, e.description, e.digits});
  w.close();
}

void Summary::write(const OutputDir& out, const CsvHeader& header) const { write(out.path("summary.csv"), header); }

std::vector<SummaryEntry> read_summary(const CsvTable& table) {
  const bool has_digits = table.has_column("digits");
  std::vector<SummaryEntry> out;
  for (size_t r = 0; r < table.rows(); ++r) {
    SummaryEntry e;
    e.key = table.cell(r, "key");
    e.value = table.cell(r, "value");
    e.description = table.has_column("description") ? table.cell(r, "description") : "";
    if (has_digits && !table.cell(r, "digits").empty()) {
      double d = 0;
      if (!parse_double(table.cell(r, "digits"), d) || d != static_cast<int>(d) || d < 1 || d > 17)
        throw InputError("summary key '" + e.key + "': digits '" + table.cell(r, "digits") + "' is not an integer in 1..17");
      e.digits = static_cast<int>(d);
    }
    if (!valid_summary_key(e.key))
      throw InputError("summary key '" + e.key + "' must be lower snake case ([a-z][a-z0-9_]*, no '__')");
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace cwm::study
