// SHA-256 (OpenSSL EVP) as lower-case hex, for upload verification and result manifests.
#pragma once

#include <string>
#include <string_view>

#include "engine/core/status.h"

namespace symscan::server {

std::string Sha256Hex(std::string_view data);
// Reads the file in 1 MiB blocks; NOT_FOUND / INTERNAL on errors.
StatusOr<std::string> Sha256File(const std::string& path);

}  // namespace symscan::server
