// The CSVs of a training run: optional `# key: value` provenance lines, one header line, one row
// per record, numbers in their shortest round-trip form. The per-epoch log has one row per epoch
// and no provenance lines; the evaluation log (train/eval_log.hpp) one row per evaluated step. A
// resumed run keeps the rows its checkpoint covers, drops the others (written after the
// checkpoint by an interrupted run) and appends.
#pragma once
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace cwm::train {

// The `# key: value` lines above the header, in order.
using LogProvenance = std::vector<std::pair<std::string, std::string>>;

class TrainingLog {
 public:
  // A new log (an existing file is replaced) ...
  static TrainingLog create(const std::string& path, std::vector<std::string> columns, const LogProvenance& provenance = {});
  // ... or the continuation of one: the header must equal `columns`; rows whose first column
  // (the epoch) exceeds `last_epoch` are dropped. A missing file starts a new log.
  static TrainingLog resume(const std::string& path, std::vector<std::string> columns, long last_epoch);
  // The continuation of a log that must exist, with the same provenance lines and header (an
  // InputError otherwise); the rows for which keep(first column) is false are dropped.
  static TrainingLog continue_existing(const std::string& path, std::vector<std::string> columns,
                                       const LogProvenance& provenance, const std::function<bool(double)>& keep);

  // Appends one row (as many values as columns): the file is replaced atomically by the log
  // with the row (io/atomic_file.hpp), so it is always a complete log.
  void append(const std::vector<double>& row);
  const std::vector<std::string>& columns() const { return columns_; }
  const std::string& path() const { return path_; }

 private:
  TrainingLog(std::string path, std::vector<std::string> columns, std::string text)
      : path_(std::move(path)), columns_(std::move(columns)), text_(std::move(text)) {}
  std::string path_;
  std::vector<std::string> columns_;
  std::string text_;  // the file's whole content
};

// "1.25", "0.1", "3e-07" (std::to_chars shortest form).
std::string format_number(double x);

}  // namespace cwm::train
