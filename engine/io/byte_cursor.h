// ByteCursor: bounds-checked reads from an in-memory file image. Internal to engine/io.
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>

namespace symscan::io_internal {

class ByteCursor {
 public:
  ByteCursor(const char* begin, const char* end) : p_(begin), begin_(begin), end_(end) {}
  explicit ByteCursor(std::string_view d) : ByteCursor(d.data(), d.data() + d.size()) {}

  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }
  std::size_t offset() const { return static_cast<std::size_t>(p_ - begin_); }
  const char* data() const { return p_; }
  bool Skip(std::size_t n) {
    if (n > remaining()) return false;
    p_ += n;
    return true;
  }
  bool Seek(std::size_t off) {
    if (off > static_cast<std::size_t>(end_ - begin_)) return false;
    p_ = begin_ + off;
    return true;
  }
  template <typename T>
  bool Read(T& out, bool big_endian = false) {
    if (sizeof(T) > remaining()) return false;
    std::memcpy(&out, p_, sizeof(T));
    if (big_endian && sizeof(T) > 1) {
      auto* b = reinterpret_cast<unsigned char*>(&out);
      std::reverse(b, b + sizeof(T));
    }
    p_ += sizeof(T);
    return true;
  }

 private:
  const char* p_;
  const char* begin_;
  const char* end_;
};

// Reads a little-endian T at `p` (caller checked bounds).
template <typename T>
inline T LoadLe(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

}  // namespace symscan::io_internal
