// Json: a small ordered JSON value for the engine's output files (stats.json, bases.json,
// result.json). Objects keep insertion order so files diff cleanly. Non-finite numbers are
// written as null (JSON has no NaN).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "engine/core/status.h"

namespace symscan {

class Json {
 public:
  using Array = std::vector<Json>;
  using Object = std::vector<std::pair<std::string, Json>>;

  Json() : v_(nullptr) {}
  Json(std::nullptr_t) : v_(nullptr) {}
  Json(bool b) : v_(b) {}
  Json(int i) : v_(static_cast<double>(i)) {}
  Json(long i) : v_(static_cast<double>(i)) {}
  Json(long long i) : v_(static_cast<double>(i)) {}
  Json(unsigned i) : v_(static_cast<double>(i)) {}
  Json(unsigned long i) : v_(static_cast<double>(i)) {}
  Json(unsigned long long i) : v_(static_cast<double>(i)) {}
  Json(double d) : v_(d) {}
  Json(float d) : v_(static_cast<double>(d)) {}
  Json(const char* s) : v_(std::string(s)) {}
  Json(std::string s) : v_(std::move(s)) {}
  Json(Array a) : v_(std::move(a)) {}

  static Json MakeObject() { Json j; j.v_ = Object{}; return j; }
  static Json MakeArray() { Json j; j.v_ = Array{}; return j; }
  template <typename Seq>
  static Json ArrayOf(const Seq& seq) {
    Json j = MakeArray();
    for (const auto& x : seq) j.push_back(Json(x));
    return j;
  }

  // Object access: inserts (or replaces) a key.
  Json& operator[](const std::string& key);
  void push_back(Json v);

  std::string Dump(int indent = 2) const;

 private:
  void DumpTo(std::string& out, int indent, int depth) const;
  std::variant<std::nullptr_t, bool, double, std::string, Array, Object> v_;
};

// Writes text to `path` atomically (temporary file + rename).
Status WriteTextFile(const std::string& path, const std::string& text);

}  // namespace symscan
