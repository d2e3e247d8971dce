// SHA-256 (OpenSSL EVP) as lower-case hex, for upload verification and result manifests.
#pragma once

#include <string>
#include <cstdint>
#include <string_view>

#include "engine/core/status.h"

namespace symscan::server {

std::string Sha256Hex(std::string_view data);

// Incremental SHA-256.
class Sha256Hasher {
 public:
  Sha256Hasher();
  ~Sha256Hasher();
  Sha256Hasher(const Sha256Hasher&) = delete;
  Sha256Hasher& operator=(const Sha256Hasher&) = delete;
  void Update(std::string_view data);
  // Hashes the first `bytes` of a file (resuming an upload); NOT_FOUND / DATA_LOSS on errors.
  Status UpdateFromFile(const std::string& path, std::uint64_t bytes);
  // The digest of everything so far (the hasher can continue).
  std::string HexDigest() const;

 private:
  void* ctx_;  // EVP_MD_CTX
};
// Reads the file in 1 MiB blocks; NOT_FOUND / INTERNAL on errors.
StatusOr<std::string> Sha256File(const std::string& path);

}  // namespace symscan::server
