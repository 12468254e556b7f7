// A whole file's bytes, for a reader that parses them in place. A regular file is mapped
// read-only and pre-faulted (MAP_POPULATE): its pages are then the page cache's own, entered into
// the page table by one system call, where reading it into a buffer costs a fresh, zero-filled
// page per 4 KiB, each one a page fault (about 9 us on this project's VMs, most of a small
// `cwm rollout` process). Anything else (a pipe, a character device) is read into memory.
//
// While a MappedFile lives, its bytes are those of the file as it was opened. Replacing the file
// by a rename, as every writer of this project does (io/atomic_file.hpp), leaves the mapped
// inode intact; truncating it in place would make the lost pages fault (SIGBUS), as with any
// mapped file, which is why a reader keeps the mapping only while it parses (io::read copies the
// tensors out and drops it).
#pragma once
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace cwm::io {

class MappedFile {
 public:
  // The file at `path`, or a cwm::InputError naming it and the cause (cannot open, is a
  // directory, read error).
  static std::shared_ptr<const MappedFile> open(const std::string& path);

  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  ~MappedFile();

  std::span<const std::byte> bytes() const { return {data_, size_}; }
  // True when the bytes are a mapping of the file (false: read into memory).
  bool mapped() const { return mapped_; }

 private:
  MappedFile() = default;
  const std::byte* data_ = nullptr;
  std::size_t size_ = 0;
  bool mapped_ = false;
  std::vector<std::byte> read_;  // the bytes when not mapped
};

}  // namespace cwm::io
