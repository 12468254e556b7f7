// Atomic study output. A study writes every file into results/<study>/.staging-<pid>/ and
// commit() moves them into results/<study>/ at the very end, so a study that fails or is
// interrupted midway leaves the previous results exactly as they were. Under MPI only rank 0
// publishes; the other ranks write nothing anywhere: their OutputDir is held in memory
// (memory_files.hpp), where CsvWriter puts what the study writes and CsvTable::read finds it
// again, and render() draws nothing.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace cwm::study {

class OutputDir {
 public:
  // Where the staged files live: on disk, published by commit(); or in memory, never published.
  enum class Where { Files, Memory };
  // Files on MPI rank 0 (and without MPI), Memory on every other rank.
  explicit OutputDir(std::filesystem::path final_dir);
  // Files: creates `final_dir` (if needed) and a fresh staging directory inside it. Staging
  // directories left by processes that no longer exist (a study killed by a signal) are removed
  // here, so they never accumulate. Memory: touches no file system at all; staging() is the
  // path the staging directory would have had, and names the files held in memory.
  OutputDir(std::filesystem::path final_dir, Where where);
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  // Without commit(), removes the staging directory and everything in it.
  ~OutputDir();

  // Where to write `filename` now (inside the staging directory). Plain file names only:
  // results/<study>/ is flat, which keeps the paper's \includegraphics paths simple.
  std::filesystem::path path(const std::string& filename) const;
  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& final_dir() const { return final_; }

  bool in_memory() const { return where_ == Where::Memory; }

  // Renames every staged file into final_dir (each rename is atomic; files of earlier runs
  // that this run did not write are left alone) and removes the staging directory. Returns the
  // committed file names, sorted. Throws if called twice or if a rename fails. In memory: returns
  // the names held and forgets the files, publishing nothing.
  std::vector<std::string> commit();
  bool committed() const { return committed_; }

 private:
  std::filesystem::path final_;
  std::filesystem::path staging_;
  Where where_;
  bool committed_ = false;
};

}  // namespace cwm::study
