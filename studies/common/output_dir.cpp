#include "common/output_dir.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <string_view>
#include <system_error>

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

OutputDir::OutputDir(fs::path final_dir) : final_(std::move(final_dir)) {
  if (final_.empty()) throw InputError("the output directory is empty");
  std::error_code ec;
  if (!dist::is_root()) {
    // Under MPI only rank 0 publishes. The other ranks run the same code after each sweep,
    // which may read back a CSV it wrote, so they stage into a private scratch directory
    // outside the results, removed at the end and never published.
    staging_ = fs::temp_directory_path() /
               ("cwm-rank" + std::to_string(dist::rank()) + "-" + std::to_string(::getpid()));
    fs::create_directory(staging_, ec);
    if (ec) throw InputError("cannot create " + staging_.string() + ": " + ec.message());
    return;
  }
  fs::create_directories(final_, ec);
  if (ec || !fs::is_directory(final_))
    throw InputError("cannot create output directory " + final_.string() + ": " + ec.message());
  remove_dead_stagings(final_);
  staging_ = final_ / (std::string(kStagingPrefix) + std::to_string(::getpid()));
  // A live staging directory with our pid can only be a second OutputDir on the same study in
  // this process; refusing it keeps the two runs from mixing their files.
  if (fs::exists(staging_))
    throw InputError("staging directory " + staging_.string() + " is already in use by this process");
  fs::create_directory(staging_, ec);
  if (ec) throw InputError("cannot create " + staging_.string() + ": " + ec.message());
}

OutputDir::~OutputDir() {
  if (committed_) return;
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
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(staging_)) {
    if (!entry.is_regular_file())
      throw InputError("staged entry " + entry.path().string() + " is not a regular file");
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  if (!dist::is_root()) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
    committed_ = true;
    return names;
  }
  for (const auto& name : names) io::publish_file_atomic((staging_ / name).string(), (final_ / name).string());
  fs::remove(staging_);
  committed_ = true;
  return names;
}

}  // namespace cwm::study
