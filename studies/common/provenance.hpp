// Where a study's numbers came from: the source revision and the toolkit version. These go
// into every CSV header so a committed result names the code that produced it.
#pragma once
#include <filesystem>
#include <string>

namespace cwm::study {

// The repository the studies were built from (CWM_SOURCE_DIR, compiled in).
std::filesystem::path source_dir();

// `git rev-parse HEAD` of `dir`, with "-dirty" appended when the working tree differs from
// HEAD outside results/ and paper/ (those hold outputs, not code that produces numbers), and
// "unknown" when git is missing or `dir` is not a repository.
std::string git_revision(const std::filesystem::path& dir = source_dir());

// The toolkit's version (the CMake project version).
std::string toolkit_version();

}  // namespace cwm::study
