#include "io/mapped_file.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/types.hpp"
#include "io/unique_fd.hpp"

namespace cwm::io {

using Fd = UniqueFd;

std::shared_ptr<const MappedFile> MappedFile::open(const std::string& path) {
  Fd in;
  in.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (in.fd < 0) throw InputError(path + ": cannot open for reading");
  struct stat st {};
  if (::fstat(in.fd, &st) != 0) throw InputError(path + ": cannot open for reading");
  if (S_ISDIR(st.st_mode)) throw InputError(path + ": cannot read: is a directory");
  std::shared_ptr<MappedFile> f(new MappedFile);
  // An empty file cannot be mapped (and needs no mapping): its span stays empty.
  if (S_ISREG(st.st_mode) && st.st_size > 0) {
    const auto size = static_cast<std::size_t>(st.st_size);
    void* p = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, in.fd, 0);
    if (p != MAP_FAILED) {
      f->data_ = static_cast<const std::byte*>(p), f->size_ = size, f->mapped_ = true;
      return f;
    }
  }
  if (S_ISREG(st.st_mode) && st.st_size == 0) return f;
  // Not mappable (a pipe, a device, a filesystem without mmap): read it to its end.
  std::byte buf[1 << 14];
  for (;;) {
    const ssize_t n = ::read(in.fd, buf, sizeof buf);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(path + ": read error");
    }
    f->read_.insert(f->read_.end(), buf, buf + n);
  }
  f->data_ = f->read_.data(), f->size_ = f->read_.size();
  return f;
}

MappedFile::~MappedFile() {
  if (mapped_) ::munmap(const_cast<std::byte*>(data_), size_);
}

}  // namespace cwm::io
