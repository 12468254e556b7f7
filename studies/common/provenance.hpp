// Where a study's numbers came from: the source revision and the toolkit version. These go
// into every CSV header so a committed result names the code that produced it.
#pragma once
#include <filesystem>
#include <string>

namespace cwm::study {

// The repository the studies were built from (CWM_SOURCE_DIR, compiled in).
std::filesystem::path source_dir();

// The newest commit of `dir` that changed anything outside results/ and paper/ (those hold
// outputs, not code that produces numbers), with "-dirty" appended when the working tree differs
// from HEAD outside them, and "unknown" when git is missing or `dir` is not a repository. A commit
// that only adds re-run results therefore leaves the revision a rerun records unchanged, so
// rerunning the studies at it reproduces the committed CSVs byte for byte, headers included.
// Falls back to HEAD when the history does not reach such a commit (a shallow clone).
std::string git_revision(const std::filesystem::path& dir = source_dir());

// The toolkit's version (the CMake project version).
std::string toolkit_version();

}  // namespace cwm::study
