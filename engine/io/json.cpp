#include "engine/io/json.h"

#include "engine/io/atomic_file.h"

#include <cmath>
#include <cstdio>

namespace symscan {

Json& Json::operator[](const std::string& key) {
  if (!std::holds_alternative<Object>(v_)) v_ = Object{};
  auto& obj = std::get<Object>(v_);
  for (auto& [k, val] : obj)
    if (k == key) return val;
  obj.emplace_back(key, Json());
  return obj.back().second;
}

void Json::push_back(Json v) {
  if (!std::holds_alternative<Array>(v_)) v_ = Array{};
  std::get<Array>(v_).push_back(std::move(v));
}

namespace {

void Escape(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  out += '"';
}

void Newline(std::string& out, int indent, int depth) {
  if (indent <= 0) return;
  out += '\n';
  out.append(static_cast<std::size_t>(indent * depth), ' ');
}

}  // namespace

void Json::DumpTo(std::string& out, int indent, int depth) const {
  if (std::holds_alternative<std::nullptr_t>(v_)) {
    out += "null";
  } else if (const bool* b = std::get_if<bool>(&v_)) {
    out += *b ? "true" : "false";
  } else if (const double* d = std::get_if<double>(&v_)) {
    if (!std::isfinite(*d)) {
      out += "null";
    } else if (*d == std::floor(*d) && std::fabs(*d) < 9.0e15) {
      out += std::to_string(static_cast<long long>(*d));
    } else {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.10g", *d);
      out += buf;
    }
  } else if (const std::string* s = std::get_if<std::string>(&v_)) {
    Escape(out, *s);
  } else if (const Array* a = std::get_if<Array>(&v_)) {
    // Arrays of plain numbers stay on one line (transforms, origins).
    bool flat = true;
    for (const auto& x : *a) flat = flat && std::holds_alternative<double>(x.v_);
    out += '[';
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (i) out += flat || indent <= 0 ? ", " : ",";
      if (!flat) Newline(out, indent, depth + 1);
      (*a)[i].DumpTo(out, indent, depth + 1);
    }
    if (!flat && !a->empty()) Newline(out, indent, depth);
    out += ']';
  } else {
    const auto& o = std::get<Object>(v_);
    out += '{';
    for (std::size_t i = 0; i < o.size(); ++i) {
      if (i) out += ',';
      Newline(out, indent, depth + 1);
      Escape(out, o[i].first);
      out += indent > 0 ? ": " : ":";
      o[i].second.DumpTo(out, indent, depth + 1);
    }
    if (!o.empty()) Newline(out, indent, depth);
    out += '}';
  }
}

std::string Json::Dump(int indent) const {
  std::string out;
  DumpTo(out, indent, 0);
  if (indent > 0) out += '\n';
  return out;
}

Status WriteTextFile(const std::string& path, const std::string& text) {
  return WriteFileAtomically(path, text, "WriteTextFile");
}

}  // namespace symscan
