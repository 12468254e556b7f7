// Atomic study output. A study writes every file into results/<study>/.staging-<pid>/ and
// commit() moves them into results/<study>/ at the very end, so a study that fails or is
// interrupted midway leaves the previous results exactly as they were. Under MPI only rank 0
// publishes; the other ranks stage into a private scratch directory that commit() removes.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace cwm::study {

class OutputDir {
 public:
  // Creates `final_dir` (if needed) and a fresh staging directory inside it. Staging
  // directories left by processes that no longer exist (a study killed by a signal) are
  // removed here, so they never accumulate.
  explicit OutputDir(std::filesystem::path final_dir);
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  // Without commit(), removes the staging directory and everything in it.
  ~OutputDir();

  // Where to write `filename` now (inside the staging directory). Plain file names only:
  // results/<study>/ is flat, which keeps the paper's \includegraphics paths simple.
  std::filesystem::path path(const std::string& filename) const;
  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& final_dir() const { return final_; }

  // Renames every staged file into final_dir (each rename is atomic; files of earlier runs
  // that this run did not write are left alone) and removes the staging directory. Returns the
  // committed file names, sorted. Throws if called twice or if a rename fails.
  std::vector<std::string> commit();
  bool committed() const { return committed_; }

 private:
  std::filesystem::path final_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace cwm::study
