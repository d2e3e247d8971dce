// TextCursor: whitespace tokenizer over an in-memory text file. Internal to engine/io.
#pragma once

#include <charconv>
#include <cstdint>
#include <string_view>
#include <system_error>

namespace symscan::io_internal {

class TextCursor {
 public:
  explicit TextCursor(std::string_view d) : p_(d.data()), end_(d.data() + d.size()) {}
  TextCursor(const char* b, const char* e) : p_(b), end_(e) {}

  bool at_end() const { return p_ >= end_; }
  const char* data() const { return p_; }
  std::size_t line() const { return line_; }

  // Next whitespace-separated token on any line; empty at end of input.
  std::string_view Token() {
    SkipSpace(true);
    const char* s = p_;
    while (p_ < end_ && !IsSpace(*p_)) ++p_;
    return {s, static_cast<std::size_t>(p_ - s)};
  }
  // Next token on the current line only; empty at end of line.
  std::string_view TokenOnLine() {
    SkipSpace(false);
    const char* s = p_;
    while (p_ < end_ && !IsSpace(*p_)) ++p_;
    return {s, static_cast<std::size_t>(p_ - s)};
  }
  // The rest of the current line (without the newline), advancing past it.
  std::string_view Line() {
    const char* s = p_;
    while (p_ < end_ && *p_ != '\n') ++p_;
    std::string_view l(s, static_cast<std::size_t>(p_ - s));
    if (p_ < end_) {
      ++p_;
      ++line_;
    }
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    return l;
  }

 private:
  static bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
  void SkipSpace(bool cross_lines) {
    while (p_ < end_ && IsSpace(*p_)) {
      if (*p_ == '\n') {
        if (!cross_lines) return;
        ++line_;
      }
      ++p_;
    }
  }
  const char* p_;
  const char* end_;
  std::size_t line_ = 1;
};

// Parses a whole token as a number; false on garbage or trailing characters.
inline bool ParseDouble(std::string_view t, double& out) {
  if (t.empty()) return false;
  if (t.front() == '+') t.remove_prefix(1);
  const auto r = std::from_chars(t.data(), t.data() + t.size(), out);
  if (r.ec == std::errc::result_out_of_range) {
    out = (t.front() == '-') ? -HUGE_VAL : HUGE_VAL;
    return r.ptr == t.data() + t.size();
  }
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

template <typename Int>
inline bool ParseInt(std::string_view t, Int& out) {
  if (t.empty()) return false;
  if (t.front() == '+') t.remove_prefix(1);
  const auto r = std::from_chars(t.data(), t.data() + t.size(), out);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

}  // namespace symscan::io_internal
