// A small, explicit binary codec for the results of a sweep's items, so that items computed on
// other MPI ranks reach every rank bit for bit (distributed_for.hpp). What it encodes:
//   - trivially copyable types (arithmetic, enums, PODs) as their bytes;
//   - std::string, std::vector, std::array, std::map, std::pair, std::tuple, std::optional,
//     and dense Eigen matrices, element by element (sizes first);
//   - structs that list their fields once: CWM_CODEC_FIELDS(a, b, c) inside the struct, or, for
//     a struct of a lower layer that must not know the codec, a free function codec_fields(s)
//     returning std::tie of its fields, found by argument-dependent lookup;
//   - classes whose state follows from their constructor's arguments (CWM_CODEC_REBUILT_FROM:
//     private tables derived from a few numbers, e.g. a fit's basis), encoded as those arguments
//     and decoded by constructing anew.
// Decoding creates values (a vector's elements, an optional's value) default-constructed, or, for
// a type without a default constructor, from the placeholder CWM_CODEC_BLANK names, which decode
// then overwrites.
// The bytes stay within one build on one machine kind (the ranks of one run): no endianness or
// versioning, which is what makes it small. Decoding checks every length against what is left,
// so truncated or corrupt bytes are a cwm::InputError, never a read past the end.
#pragma once
#include <Eigen/Core>
#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/types.hpp"

// Inside a struct: the fields the codec encodes, in order, named once.
#define CWM_CODEC_FIELDS(...)                                            \
  auto codec_fields() { return std::tie(__VA_ARGS__); }                  \
  auto codec_fields() const { return std::tie(__VA_ARGS__); }

// At namespace scope of `Type`'s namespace (or an enclosing one reached by argument-dependent
// lookup): the fields of a struct the codec may not touch (a lower layer's), named once, e.g.
//   CWM_CODEC_FIELDS_OF(Scheme, s, s.name, s.steps)
#define CWM_CODEC_FIELDS_OF(Type, v, ...)                                            \
  template <class CodecT>                                                            \
    requires std::same_as<std::remove_const_t<CodecT>, Type>                         \
  auto codec_fields(CodecT& v) {                                                     \
    return std::tie(__VA_ARGS__);                                                    \
  }

// At namespace scope of `Type`'s namespace: `Type` is encoded as the constructor arguments its
// accessors return, and decoded as Type(arguments...), e.g.
//   CWM_CODEC_REBUILT_FROM(HodgeBasis, b, b.dim(), b.phi_degree(), b.curl_degree(), b.radius(), b.boundary())
#define CWM_CODEC_REBUILT_FROM(Type, v, ...)                                         \
  template <class CodecT>                                                            \
    requires std::same_as<std::remove_const_t<CodecT>, Type>                         \
  auto codec_rebuild_args(CodecT& v) {                                               \
    return std::make_tuple(__VA_ARGS__);                                             \
  }

// At namespace scope of `Type`'s namespace, for a type without a default constructor: the
// placeholder decode creates before it decodes into it (its every encoded part is overwritten).
#define CWM_CODEC_BLANK(Type, ...)                                                   \
  inline Type codec_blank(std::type_identity<Type>) { return __VA_ARGS__; }

namespace cwm::study::codec {

class Writer {
 public:
  void raw(const void* data, std::size_t n) {
    const auto* p = static_cast<const std::byte*>(data);
    bytes_.insert(bytes_.end(), p, p + n);
  }
  const std::vector<std::byte>& bytes() const { return bytes_; }
  std::vector<std::byte> take() { return std::move(bytes_); }

 private:
  std::vector<std::byte> bytes_;
};

class Reader {
 public:
  explicit Reader(std::span<const std::byte> bytes) : bytes_(bytes) {}
  void raw(void* data, std::size_t n) {
    if (n > bytes_.size() - pos_) throw InputError("codec: the encoded bytes end early (corrupt or truncated)");
    if (n) std::memcpy(data, bytes_.data() + pos_, n);
    pos_ += n;
  }
  // A length read from the bytes, checked against what is left (each element takes >= 1 byte
  // unless it is empty, so a corrupt length cannot make decode allocate without bound).
  std::size_t length(std::size_t min_bytes_each) {
    std::uint64_t n = 0;
    raw(&n, sizeof n);
    if (min_bytes_each && n > (bytes_.size() - pos_) / min_bytes_each)
      throw InputError("codec: an encoded length exceeds the bytes left (corrupt or truncated)");
    return static_cast<std::size_t>(n);
  }
  std::size_t remaining() const { return bytes_.size() - pos_; }
  bool done() const { return pos_ == bytes_.size(); }

 private:
  std::span<const std::byte> bytes_;
  std::size_t pos_ = 0;
};

template <class T>
concept HasMemberFields = requires(T& t) { t.codec_fields(); };
template <class T>
concept HasFreeFields = requires(T& t) { codec_fields(t); };
template <class T>
concept HasFields = HasMemberFields<T> || HasFreeFields<T>;
template <class T>
concept RebuiltFromArgs = requires(T& t) { codec_rebuild_args(t); };
template <class T>
concept HasBlank = requires { codec_blank(std::type_identity<T>{}); };

// The value decode starts from when it must create one.
template <class T>
T blank() {
  if constexpr (std::default_initializable<T>) return T{};
  else {
    static_assert(HasBlank<T>, "codec: a type without a default constructor needs CWM_CODEC_BLANK");
    return codec_blank(std::type_identity<T>{});
  }
}

template <class T>
auto fields_of(T& v) {
  if constexpr (HasMemberFields<std::remove_const_t<T>>) return v.codec_fields();
  else return codec_fields(v);
}

template <class T> struct IsVector : std::false_type {};
template <class T, class A> struct IsVector<std::vector<T, A>> : std::true_type {};
template <class T> struct IsMap : std::false_type {};
template <class K, class V, class C, class A> struct IsMap<std::map<K, V, C, A>> : std::true_type {};
template <class T> struct IsArray : std::false_type {};
template <class T, std::size_t N> struct IsArray<std::array<T, N>> : std::true_type {};
template <class T> struct IsPair : std::false_type {};
template <class A, class B> struct IsPair<std::pair<A, B>> : std::true_type {};
template <class T> struct IsTuple : std::false_type {};
template <class... T> struct IsTuple<std::tuple<T...>> : std::true_type {};
template <class T> struct IsOptional : std::false_type {};
template <class T> struct IsOptional<std::optional<T>> : std::true_type {};
template <class T> struct IsEigenDense : std::false_type {};
template <class S, int R, int C, int O, int MR, int MC>
struct IsEigenDense<Eigen::Matrix<S, R, C, O, MR, MC>> : std::true_type {};

template <class T> void encode(Writer& w, const T& v);
template <class T> void decode(Reader& r, T& v);

template <class T>
void encode(Writer& w, const T& v) {
  if constexpr (HasFields<T>) {
    std::apply([&](const auto&... f) { (encode(w, f), ...); }, fields_of(v));
  } else if constexpr (RebuiltFromArgs<T>) {
    encode(w, codec_rebuild_args(v));
  } else if constexpr (std::is_same_v<T, std::string>) {
    const std::uint64_t n = v.size();
    w.raw(&n, sizeof n);
    w.raw(v.data(), v.size());
  } else if constexpr (std::is_same_v<T, std::vector<bool>>) {  // packed: no references to its elements
    const std::uint64_t n = v.size();
    w.raw(&n, sizeof n);
    for (const bool b : v) {
      const std::uint8_t byte = b;
      w.raw(&byte, 1);
    }
  } else if constexpr (IsVector<T>::value || IsMap<T>::value) {
    const std::uint64_t n = v.size();
    w.raw(&n, sizeof n);
    for (const auto& e : v) encode(w, e);
  } else if constexpr (IsArray<T>::value) {
    for (const auto& e : v) encode(w, e);
  } else if constexpr (IsPair<T>::value) {
    encode(w, v.first), encode(w, v.second);
  } else if constexpr (IsTuple<T>::value) {
    std::apply([&](const auto&... e) { (encode(w, e), ...); }, v);
  } else if constexpr (IsOptional<T>::value) {
    const std::uint8_t has = v.has_value();
    w.raw(&has, 1);
    if (has) encode(w, *v);
  } else if constexpr (IsEigenDense<T>::value) {
    const std::int64_t rows = v.rows(), cols = v.cols();
    w.raw(&rows, sizeof rows), w.raw(&cols, sizeof cols);
    for (Eigen::Index i = 0; i < v.size(); ++i) encode(w, v.data()[i]);
  } else {
    static_assert(std::is_trivially_copyable_v<T>, "codec: list the struct's fields with CWM_CODEC_FIELDS");
    w.raw(&v, sizeof v);
  }
}

template <class T>
void decode(Reader& r, T& v) {
  if constexpr (HasFields<T>) {
    std::apply([&](auto&... f) { (decode(r, f), ...); }, fields_of(v));
  } else if constexpr (RebuiltFromArgs<T>) {
    auto args = codec_rebuild_args(std::as_const(v));  // the argument types, from the value at hand
    decode(r, args);
    v = std::make_from_tuple<T>(std::move(args));
  } else if constexpr (std::is_same_v<T, std::string>) {
    v.resize(r.length(1));
    r.raw(v.data(), v.size());
  } else if constexpr (std::is_same_v<T, std::vector<bool>>) {
    v.assign(r.length(1), false);
    for (std::size_t i = 0; i < v.size(); ++i) {
      std::uint8_t byte = 0;
      r.raw(&byte, 1);
      v[i] = byte != 0;
    }
  } else if constexpr (IsVector<T>::value) {
    using E = typename T::value_type;
    v.clear();
    const std::size_t n = r.length(std::is_empty_v<E> ? 0 : 1);
    if constexpr (std::default_initializable<E>) {
      v.resize(n);
      for (auto& e : v) decode(r, e);
    } else {
      v.reserve(n);
      for (std::size_t i = 0; i < n; ++i) {
        E e = blank<E>();
        decode(r, e);
        v.push_back(std::move(e));
      }
    }
  } else if constexpr (IsMap<T>::value) {
    v.clear();
    const std::size_t n = r.length(1);
    for (std::size_t i = 0; i < n; ++i) {
      std::pair<typename T::key_type, typename T::mapped_type> e{blank<typename T::key_type>(),
                                                                 blank<typename T::mapped_type>()};
      decode(r, e);
      v.insert(v.end(), std::move(e));
    }
  } else if constexpr (IsArray<T>::value) {
    for (auto& e : v) decode(r, e);
  } else if constexpr (IsPair<T>::value) {
    decode(r, v.first), decode(r, v.second);
  } else if constexpr (IsTuple<T>::value) {
    std::apply([&](auto&... e) { (decode(r, e), ...); }, v);
  } else if constexpr (IsOptional<T>::value) {
    std::uint8_t has = 0;
    r.raw(&has, 1);
    if (has) {
      typename T::value_type x = blank<typename T::value_type>();
      decode(r, x);
      v = std::move(x);
    } else {
      v.reset();
    }
  } else if constexpr (IsEigenDense<T>::value) {
    std::int64_t rows = 0, cols = 0;
    r.raw(&rows, sizeof rows), r.raw(&cols, sizeof cols);
    if (rows < 0 || cols < 0) throw InputError("codec: a negative matrix size (corrupt bytes)");
    if (T::RowsAtCompileTime != Eigen::Dynamic && rows != T::RowsAtCompileTime)
      throw InputError("codec: a fixed-size matrix of the wrong row count (corrupt bytes)");
    if (T::ColsAtCompileTime != Eigen::Dynamic && cols != T::ColsAtCompileTime)
      throw InputError("codec: a fixed-size matrix of the wrong column count (corrupt bytes)");
    // Every element takes at least one byte: check before allocating.
    if (cols && static_cast<std::uint64_t>(rows) > r.remaining() / static_cast<std::uint64_t>(cols))
      throw InputError("codec: an encoded matrix size exceeds the bytes left (corrupt or truncated)");
    v.resize(rows, cols);
    for (Eigen::Index i = 0; i < v.size(); ++i) decode(r, v.data()[i]);
  } else {
    static_assert(std::is_trivially_copyable_v<T>, "codec: list the struct's fields with CWM_CODEC_FIELDS");
    r.raw(&v, sizeof v);
  }
}

// The bytes of `v`, and `v` back from them (every byte must be used).
template <class T>
std::vector<std::byte> to_bytes(const T& v) {
  Writer w;
  encode(w, v);
  return w.take();
}
template <class T>
T from_bytes(std::span<const std::byte> bytes) {
  Reader r(bytes);
  T v = blank<T>();
  decode(r, v);
  if (!r.done()) throw InputError("codec: bytes left over after decoding (a type mismatch)");
  return v;
}

}  // namespace cwm::study::codec
