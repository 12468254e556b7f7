#include "common/memory_files.hpp"

#include <algorithm>
#include <map>
#include <mutex>
#include <set>

#include "core/types.hpp"

namespace cwm::study::memory_files {
namespace fs = std::filesystem;
namespace {

// One store per process. Guarded: the store is small and rarely touched, and a study may write a
// CSV from a worker thread.
struct Store {
  std::mutex mutex;
  std::set<fs::path> dirs;
  std::map<fs::path, std::string> files;
};

Store& store() {
  static Store s;
  return s;
}

}  // namespace

void hold(const fs::path& dir) {
  Store& s = store();
  const std::lock_guard lock(s.mutex);
  if (!s.dirs.insert(dir).second) throw InputError("in-memory output directory " + dir.string() + " is already in use");
}

bool held(const fs::path& file) {
  Store& s = store();
  const std::lock_guard lock(s.mutex);
  return s.dirs.count(file.parent_path()) > 0;
}

void put(const fs::path& file, std::string text) {
  Store& s = store();
  const std::lock_guard lock(s.mutex);
  if (!s.dirs.count(file.parent_path())) throw InputError(file.string() + " is not in an in-memory output directory");
  s.files[file] = std::move(text);
}

bool get(const fs::path& file, std::string& text) {
  Store& s = store();
  const std::lock_guard lock(s.mutex);
  const auto it = s.files.find(file);
  if (it == s.files.end()) return false;
  text = it->second;
  return true;
}

std::vector<std::string> names(const fs::path& dir) {
  Store& s = store();
  const std::lock_guard lock(s.mutex);
  std::vector<std::string> out;
  for (const auto& [path, text] : s.files)
    if (path.parent_path() == dir) out.push_back(path.filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

void release(const fs::path& dir) {
  Store& s = store();
  const std::lock_guard lock(s.mutex);
  s.dirs.erase(dir);
  std::erase_if(s.files, [&](const auto& e) { return e.first.parent_path() == dir; });
}

}  // namespace cwm::study::memory_files
