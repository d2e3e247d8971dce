// Random identifiers for jobs ("j-" + 16 hex digits) and server-chosen uploads ("u-...").
#pragma once

#include <string>

namespace symscan::server {

// `prefix` followed by 64 random bits in hex. Thread-safe.
std::string NewId(const std::string& prefix);

}  // namespace symscan::server
