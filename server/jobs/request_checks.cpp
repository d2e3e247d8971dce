#include "server/jobs/request_checks.h"

#include <cctype>
#include <cstdio>
#include <string>

#include "engine/io/read_scan.h"
#include "server/logging/log_value.h"

namespace symscan::server {

Status CheckId(std::string_view field, std::string_view id) {
  if (id.empty()) return InvalidArgumentError(std::string(field) + " is empty");
  if (id.size() > 64) return InvalidArgumentError(std::string(field) + " is longer than 64 characters");
  for (const char c : id) {
    const auto u = static_cast<unsigned char>(c);
    if (!std::isalnum(u) && c != '-' && c != '_')
      return InvalidArgumentError(std::string(field) + " " + LogValue(id) + " is not an id (A-Z a-z 0-9 - _ only)");
  }
  return Status::Ok();
}

Status CheckText(std::string_view field, std::string_view value) {
  for (std::size_t i = 0; i < value.size(); ++i) {
    const auto u = static_cast<unsigned char>(value[i]);
    if (u < 0x20 || u == 0x7f) {
      char buf[96];
      std::snprintf(buf, sizeof buf, " contains a control character (byte 0x%02x at offset %zu)", u, i);
      return InvalidArgumentError(std::string(field) + buf + "; names and paths may not");
    }
  }
  return Status::Ok();
}

Status CheckScanExtension(std::string_view field, std::string_view name) {
  if (IsScanFileName(name)) return Status::Ok();
  return InvalidArgumentError(std::string(field) + " " + LogValue(name) + " has no extension symscan reads (" +
                              kScanExtensions + ")");
}

}  // namespace symscan::server
