// The per-epoch CSV of a training run: one header line, one row per epoch, numbers in their
// shortest round-trip form. A resumed run keeps the rows of the epochs its checkpoint covers,
// drops any later ones (written after the checkpoint by an interrupted run) and appends.
#pragma once
#include <string>
#include <vector>

namespace cwm::train {

class TrainingLog {
 public:
  // A new log (an existing file is replaced) ...
  static TrainingLog create(const std::string& path, std::vector<std::string> columns);
  // ... or the continuation of one: the header must equal `columns`; rows whose first column
  // (the epoch) exceeds `last_epoch` are dropped. A missing file starts a new log.
  static TrainingLog resume(const std::string& path, std::vector<std::string> columns, long last_epoch);

  // Appends one row (as many values as columns) and flushes it to disk.
  void append(const std::vector<double>& row);
  const std::vector<std::string>& columns() const { return columns_; }
  const std::string& path() const { return path_; }

 private:
  TrainingLog(std::string path, std::vector<std::string> columns) : path_(std::move(path)), columns_(std::move(columns)) {}
  std::string path_;
  std::vector<std::string> columns_;
};

// "1.25", "0.1", "3e-07" (std::to_chars shortest form).
std::string format_number(double x);

}  // namespace cwm::train
