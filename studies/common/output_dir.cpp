#include "common/output_dir.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <string_view>
#include <system_error>

#include "common/memory_files.hpp"
#include "core/types.hpp"
#include "distributed/communicator.hpp"
#include "io/atomic_file.hpp"

namespace cwm::study {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kStagingPrefix = ".staging-";

// Whether process `pid` still exists (EPERM means it exists but belongs to someone else).
bool process_alive(long pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

void remove_dead_stagings(const fs::path& dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!name.starts_with(kStagingPrefix) || !entry.is_directory()) continue;
    const std::string pid_text = name.substr(kStagingPrefix.size());
    if (pid_text.empty() || pid_text.find_first_not_of("0123456789") != std::string::npos) continue;
    if (!process_alive(std::stol(pid_text))) fs::remove_all(entry.path(), ec);
  }
}

}  // namespace

OutputDir::OutputDir(fs::path final_dir)
    : OutputDir(std::move(final_dir), dist::is_root() ? Where::Files : Where::Memory) {}

OutputDir::OutputDir(fs::path final_dir, Where where) : final_(std::move(final_dir)), where_(where) {
  if (final_.empty()) throw InputError("the output directory is empty");
  staging_ = final_ / (std::string(kStagingPrefix) + std::to_string(::getpid()));
  if (where_ == Where::Memory) {
    // Under MPI the ranks other than 0 run the same code after each sweep, which may read back a
    // CSV it wrote; they hold the files in memory and create nothing (not even final_dir).
    memory_files::hold(staging_);
    return;
  }
  std::error_code ec;
  fs::create_directories(final_, ec);
  if (ec || !fs::is_directory(final_))
    throw InputError("cannot create output directory " + final_.string() + ": " + ec.message());
  remove_dead_stagings(final_);
  // A live staging directory with our pid can only be a second OutputDir on the same study in
  // this process; refusing it keeps the two runs from mixing their files.
  if (fs::exists(staging_))
    throw InputError("staging directory " + staging_.string() + " is already in use by this process");
  fs::create_directory(staging_, ec);
  if (ec) throw InputError("cannot create " + staging_.string() + ": " + ec.message());
}

OutputDir::~OutputDir() {
  if (committed_) return;
  if (where_ == Where::Memory) {
    memory_files::release(staging_);
    return;
  }
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

fs::path OutputDir::path(const std::string& filename) const {
  const fs::path p(filename);
  if (filename.empty() || p.has_parent_path() || filename == "." || filename == ".." || filename[0] == '.')
    throw InputError("output file name '" + filename + "' must be a plain name without directories or a leading '.'");
  if (committed_) throw InputError("output directory " + final_.string() + " was already committed");
  return staging_ / p;
}

std::vector<std::string> OutputDir::commit() {
  if (committed_) throw InputError("output directory " + final_.string() + " was already committed");
  if (where_ == Where::Memory) {
    std::vector<std::string> names = memory_files::names(staging_);
    memory_files::release(staging_);
    committed_ = true;
    return names;
  }
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(staging_)) {
    if (!entry.is_regular_file())
      throw InputError("staged entry " + entry.path().string() + " is not a regular file");
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  for (const auto& name : names) io::publish_file_atomic((staging_ / name).string(), (final_ / name).string());
  fs::remove(staging_);
  committed_ = true;
  return names;
}

}  // namespace cwm::study
