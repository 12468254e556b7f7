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

TrainingLog TrainingLog::create(const std::string& path, std::vector<std::string> columns) {
  io::write_file_atomic(path, join(columns) + "\n");
  return TrainingLog(path, std::move(columns));
}

TrainingLog TrainingLog::resume(const std::string& path, std::vector<std::string> columns, long last_epoch) {
  std::ifstream in(path);
  if (!in) return create(path, std::move(columns));
  std::string header, line, kept;
  std::getline(in, header);
  if (header != join(columns))
    throw InputError(path + ": the training log's columns differ from this run's (is it the log of another run?)");
  kept = header + "\n";
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const long epoch = std::strtol(line.c_str(), nullptr, 10);
    if (epoch <= last_epoch) kept += line + "\n";
  }
  io::write_file_atomic(path, kept);
  return TrainingLog(path, std::move(columns));
}

void TrainingLog::append(const std::vector<double>& row) {
  if (row.size() != columns_.size())
    throw std::logic_error("training log: " + std::to_string(row.size()) + " values for " + std::to_string(columns_.size()) + " columns");
  std::ofstream out(path_, std::ios::app);
  for (size_t i = 0; i < row.size(); ++i) out << (i ? "," : "") << format_number(row[i]);
  out << "\n";
  out.flush();
  if (!out) throw InputError(path_ + ": cannot append to the training log");
}

}  // namespace cwm::train
