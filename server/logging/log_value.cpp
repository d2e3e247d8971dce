#include "server/logging/log_value.h"

#include <cstdio>

namespace symscan::server {
namespace {

bool PlainToken(std::string_view v) {
  if (v.empty()) return false;
  for (const char c : v) {
    const auto u = static_cast<unsigned char>(c);
    const bool ok = (u >= 'a' && u <= 'z') || (u >= 'A' && u <= 'Z') || (u >= '0' && u <= '9') || c == '-' || c == '_' ||
                    c == '.' || c == '/' || c == ':' || c == '@' || c == '+' || c == ',';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

std::string LogValue(std::string_view value) {
  if (PlainToken(value)) return std::string(value);
  std::string out = "\"";
  for (const char c : value) {
    const auto u = static_cast<unsigned char>(c);
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (u < 0x20 || u >= 0x7f) {  // >= 0x80 too: NEL, U+2028/9 and bidi controls are UTF-8
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\x%02x", u);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  out += '"';
  return out;
}

}  // namespace symscan::server
