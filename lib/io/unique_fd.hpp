// A POSIX file descriptor owned by a scope, so that every early exit closes it (io's readers and
// writers use POSIX calls: fsync before a rename publishes a file, mmap to read one in place).
#pragma once
#include <unistd.h>

namespace cwm::io {

struct UniqueFd {
  int fd = -1;
  UniqueFd() = default;
  explicit UniqueFd(int f) : fd(f) {}
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  ~UniqueFd() {
    if (fd >= 0) ::close(fd);
  }
  // Hands the descriptor over (for a caller that closes it itself and checks the result).
  int release() {
    const int f = fd;
    fd = -1;
    return f;
  }
};

}  // namespace cwm::io
