#pragma once

// FNV-1a over bytes: content hashes that two runs (or a producer and its mirror) can compare.

#include <cstddef>
#include <cstdint>

namespace glocal {

class Fnv1a {
 public:
  void Add(const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) h_ = (h_ ^ p[i]) * 1099511628211ull;
  }
  // The object representation of a trivially copyable value (little-endian on this platform).
  template <class T>
  void Add(const T& v) {
    Add(&v, sizeof(v));
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_ = 1469598103934665603ull;
};

}  // namespace glocal
