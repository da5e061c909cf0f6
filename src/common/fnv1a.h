#pragma once
// FNV-1a, 64-bit: the one hash behind config hashes, model checksums and the tests that pin
// bytes. It detects accidental change, not tampering.

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>

namespace aos {

class Fnv1a64 {
 public:
  void bytes(const void* data, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ c[i]) * 1099511628211ULL;
  }
  /// The object representation of `v`: for plain values and fixed-size Eigen types, not
  /// for types with padding or pointers.
  template <class T>
  void value(const T& v) {
    static_assert(!std::is_pointer_v<T>, "hash what it points to");
    bytes(&v, sizeof v);
  }
  std::uint64_t digest() const { return h_; }

 private:
  std::uint64_t h_ = 14695981039346656037ULL;
};

inline std::uint64_t fnv1a_64(std::string_view text) {
  Fnv1a64 h;
  h.bytes(text.data(), text.size());
  return h.digest();
}

}  // namespace aos
