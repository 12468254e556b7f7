// A tensor's raw little-endian data, immutable once made: bytes of its own, or a view of bytes
// another object owns (a mapped file, io/mapped_file.hpp) and that the view keeps alive. io::read
// parses a file's tensors as views of its mapping, so that loading weights copies each value
// once, from the page cache into the model's matrices, instead of into a read buffer, a tensor,
// then the matrices. Copies share the bytes (they never change).
#pragma once
#include <algorithm>
#include <cstddef>
#include <memory>
#include <span>
#include <utility>
#include <vector>

namespace cwm::io {

class TensorBytes {
 public:
  TensorBytes() = default;
  // Bytes of its own (implicit: a vector of bytes is a tensor's data).
  TensorBytes(std::vector<std::byte> owned) {  // NOLINT(google-explicit-constructor)
    auto v = std::make_shared<const std::vector<std::byte>>(std::move(owned));
    view_ = std::span<const std::byte>(*v);
    owner_ = std::move(v);
  }
  // A view of `bytes`, which `owner` keeps valid.
  static TensorBytes view(std::shared_ptr<const void> owner, std::span<const std::byte> bytes) {
    TensorBytes t;
    t.owner_ = std::move(owner), t.view_ = bytes, t.is_view_ = true;
    return t;
  }

  TensorBytes(const TensorBytes&) = default;
  TensorBytes& operator=(const TensorBytes&) = default;
  // A moved-from value is empty, as a moved-from vector.
  TensorBytes(TensorBytes&& o) noexcept
      : owner_(std::move(o.owner_)), view_(std::exchange(o.view_, {})), is_view_(std::exchange(o.is_view_, false)) {}
  TensorBytes& operator=(TensorBytes&& o) noexcept {
    owner_ = std::move(o.owner_), view_ = std::exchange(o.view_, {}), is_view_ = std::exchange(o.is_view_, false);
    return *this;
  }

  const std::byte* data() const { return view_.data(); }
  std::size_t size() const { return view_.size(); }
  bool empty() const { return view_.empty(); }
  const std::byte* begin() const { return view_.data(); }
  const std::byte* end() const { return view_.data() + view_.size(); }
  std::span<const std::byte> span() const { return view_; }
  // True for a view of another object's bytes (a mapped file's), false for bytes of its own.
  bool is_view() const { return is_view_; }

  friend bool operator==(const TensorBytes& a, const TensorBytes& b) { return std::ranges::equal(a.view_, b.view_); }

 private:
  std::shared_ptr<const void> owner_;
  std::span<const std::byte> view_;
  bool is_view_ = false;
};

}  // namespace cwm::io
