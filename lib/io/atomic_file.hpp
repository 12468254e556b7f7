// Writing an output file so that readers never see a partial one: the bytes go to a temporary
// file beside the target (same directory, hence same filesystem), are flushed to disk, and the
// temporary is renamed over the target. rename(2) within one filesystem is atomic, so the
// target is either the old file or the complete new one, even if the process dies mid-write.
#pragma once
#include <cstddef>
#include <span>
#include <string>
#include <string_view>

namespace cwm::io {

// The temporary used for `path`: "<path>.tmp.<pid>" (the pid keeps concurrent writers apart).
std::string temporary_path_for(const std::string& path);

// Writes `bytes` to `path` atomically. On any error the temporary is removed and a
// cwm::InputError naming `path` and the cause is thrown; the target is left untouched.
void write_file_atomic(const std::string& path, std::span<const std::byte> bytes);
void write_file_atomic(const std::string& path, std::string_view text);

// The same publication for a file another writer has already written completely at `written`
// (e.g. a study's staged output, or a file gnuplot wrote): its data are flushed to disk, it is
// renamed over `path` (same filesystem: `written` must be in the same directory tree) and the
// directory entry is flushed. On an error `written` is left in place and a cwm::InputError
// naming `path` is thrown.
void publish_file_atomic(const std::string& written, const std::string& path);

}  // namespace cwm::io
