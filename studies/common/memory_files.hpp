// The files of an OutputDir that does not publish (an MPI rank other than 0): what a study writes
// there through CsvWriter is kept in this process's memory under the path it would have had, and
// CsvTable::read finds it there. The code after a sweep, which reads some of its own CSVs back
// (rotation's slopes, sampling's averages, learned_curl's and convergence's tables for their
// figures), so runs unchanged on every rank, and only rank 0 creates files or directories.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace cwm::study::memory_files {

// From now on, files directly inside `dir` are held in memory. A cwm::InputError if it already is.
void hold(const std::filesystem::path& dir);
// Whether `file` lies directly inside a held directory.
bool held(const std::filesystem::path& file);
// Stores (or replaces) the text of `file`, which must be held.
void put(const std::filesystem::path& file, std::string text);
// The text of a stored `file`, or false (a copy: the store may change after the call).
bool get(const std::filesystem::path& file, std::string& text);
// The names of the files stored under `dir`, sorted.
std::vector<std::string> names(const std::filesystem::path& dir);
// Forgets `dir` and every file stored under it.
void release(const std::filesystem::path& dir);

}  // namespace cwm::study::memory_files
