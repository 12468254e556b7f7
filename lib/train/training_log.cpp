#include "train/training_log.hpp"

#include <array>
#include <charconv>
#include <fstream>
#include <sstream>

#include "core/types.hpp"
#include "io/atomic_file.hpp"

namespace cwm::train {

namespace {
std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) {
    if (i) s += ',';
    s += v[i];
  }
  return s;
}
}  // namespace

std::string format_number(double x) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), x);
  return std::string(buf.data(), r.ptr);
}

namespace {
// The provenance lines and the header line, as written.
std::string head_text(const std::vector<std::string>& columns, const LogProvenance& provenance) {
  std::string s;
  for (const auto& [key, value] : provenance) s += "# " + key + ": " + value + "\n";
  return s + join(columns) + "\n";
}

// Rewrites `in` (positioned after its head) to `path` with the rows keep() accepts; returns
// the text written.
std::string keep_rows(std::ifstream& in, const std::string& path, std::string kept, const std::function<bool(double)>& keep) {
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && keep(std::strtod(line.c_str(), nullptr))) kept += line + "\n";
  io::write_file_atomic(path, kept);
  return kept;
}
}  // namespace

TrainingLog TrainingLog::create(const std::string& path, std::vector<std::string> columns, const LogProvenance& provenance) {
  std::string text = head_text(columns, provenance);
  io::write_file_atomic(path, text);
  return TrainingLog(path, std::move(columns), std::move(text));
}

TrainingLog TrainingLog::resume(const std::string& path, std::vector<std::string> columns, long last_epoch) {
  std::ifstream in(path);
  if (!in) return create(path, std::move(columns));
  std::string header;
  std::getline(in, header);
  if (header != join(columns))
    throw InputError(path + ": the training log's columns differ from this run's (is it the log of another run?)");
  std::string text = keep_rows(in, path, header + "\n", [&](double epoch) { return epoch <= double(last_epoch); });
  return TrainingLog(path, std::move(columns), std::move(text));
}

TrainingLog TrainingLog::continue_existing(const std::string& path, std::vector<std::string> columns,
                                           const LogProvenance& provenance, const std::function<bool(double)>& keep) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": no log to continue (the resumed run must continue the log of its first part)");
  const std::string expected = head_text(columns, provenance);
  std::string head;
  for (size_t lines = provenance.size() + 1, k = 0; k < lines; ++k) {
    std::string line;
    if (!std::getline(in, line)) break;
    head += line + "\n";
  }
  if (head != expected)
    throw InputError(path + ": the log's provenance or columns differ from this run's (is it the log of another run?)");
  std::string text = keep_rows(in, path, head, keep);
  return TrainingLog(path, std::move(columns), std::move(text));
}

void TrainingLog::append(const std::vector<double>& row) {
  if (row.size() != columns_.size())
    throw std::logic_error("training log: " + std::to_string(row.size()) + " values for " + std::to_string(columns_.size()) + " columns");
  // The whole log is rewritten atomically rather than appended to: an append killed midway
  // leaves a partial last row, which a resumed run would keep (its epoch can be complete).
  // The logs are small (a row per epoch or per evaluation), so the rewrite costs nothing.
  for (size_t i = 0; i < row.size(); ++i) {
    if (i) text_ += ',';
    text_ += format_number(row[i]);
  }
  text_ += "\n";
  io::write_file_atomic(path_, text_);
}

}  // namespace cwm::train
