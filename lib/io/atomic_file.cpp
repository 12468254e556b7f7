#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "core/types.hpp"
#include "io/unique_fd.hpp"

namespace cwm::io {

namespace {

// POSIX rather than std::ofstream because only fsync() guarantees the data reach the disk
// before the rename publishes them.
using Fd = UniqueFd;

[[noreturn]] void fail(const std::string& path, const std::string& tmp, const std::string& what) {
  std::error_code ignored;
  std::filesystem::remove(tmp, ignored);
  throw InputError(path + ": cannot write: " + what);
}

std::string errno_text(const char* op) { return std::string(op) + ": " + std::strerror(errno); }

// Renames `tmp` over `path`, then flushes the directory so the new entry survives a crash of the
// machine too (a killed process needs only the rename). The directory flush is best effort:
// some filesystems refuse fsync on a directory, and the rename has already happened.
void rename_and_sync_dir(const std::string& tmp, const std::string& path, bool remove_tmp_on_error) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    if (remove_tmp_on_error) fail(path, tmp, "rename: " + ec.message());
    throw InputError(path + ": cannot write: rename: " + ec.message());
  }
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  Fd d;
  d.fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (d.fd >= 0) ::fsync(d.fd);
}

}  // namespace

std::string temporary_path_for(const std::string& path) {
  return path + ".tmp." + std::to_string(::getpid());
}

void write_file_atomic(const std::string& path, std::span<const std::byte> bytes) {
  const std::string tmp = temporary_path_for(path);
  Fd out;
  out.fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (out.fd < 0) fail(path, tmp, errno_text("open"));

  const std::byte* p = bytes.data();
  size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(out.fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(path, tmp, errno_text("write"));
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  if (::fsync(out.fd) != 0) fail(path, tmp, errno_text("fsync"));
  // close() can report a deferred write error (e.g. on network filesystems): check it.
  if (::close(out.release()) != 0) fail(path, tmp, errno_text("close"));

  rename_and_sync_dir(tmp, path, true);
}

void write_file_atomic(const std::string& path, std::string_view text) {
  write_file_atomic(path, std::as_bytes(std::span<const char>(text.data(), text.size())));
}

void publish_file_atomic(const std::string& written, const std::string& path) {
  Fd in;
  in.fd = ::open(written.c_str(), O_RDONLY | O_CLOEXEC);
  if (in.fd < 0) throw InputError(path + ": cannot write: open " + written + ": " + std::strerror(errno));
  if (::fsync(in.fd) != 0) throw InputError(path + ": cannot write: fsync " + written + ": " + std::strerror(errno));
  rename_and_sync_dir(written, path, false);
}

}  // namespace cwm::io
