// SHA-256 through OpenSSL's EVP interface (EVP_MD_CTX with EVP_sha256), as lower-case hex:
// upload verification (UploadSession::Finish) and the sha256 of each result file in a job's
// manifest (BuildStoredResult).
#pragma once

#include <openssl/types.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "engine/core/status.h"

namespace symscan::server {

// The digest of `data`. INTERNAL only if OpenSSL itself fails.
StatusOr<std::string> Sha256Hex(std::string_view data);

// Reads the file in 1 MiB blocks; NOT_FOUND if it does not exist, INTERNAL on other errors.
StatusOr<std::string> Sha256File(const std::string& path);

// Streaming SHA-256: Update() any number of times, HexDigest() whenever the digest so far is
// needed (the hasher continues afterwards). Not thread-safe; one hasher per upload session.
class Sha256Hasher {
 public:
  Sha256Hasher();
  Sha256Hasher(const Sha256Hasher&) = delete;
  Sha256Hasher& operator=(const Sha256Hasher&) = delete;
  Sha256Hasher(Sha256Hasher&&) noexcept = default;
  Sha256Hasher& operator=(Sha256Hasher&&) noexcept = default;

  // Starts over, as if newly constructed.
  Status Reset();
  Status Update(std::string_view data);
  // Hashes the first `bytes` of a file (resuming an upload). NOT_FOUND if it cannot be
  // opened, DATA_LOSS if it is shorter than `bytes`.
  Status UpdateFromFile(const std::string& path, std::uint64_t bytes);
  // The digest of everything so far.
  StatusOr<std::string> HexDigest() const;

 private:
  struct CtxFree {
    void operator()(EVP_MD_CTX* ctx) const;
  };
  std::unique_ptr<EVP_MD_CTX, CtxFree> ctx_;
  bool ok_ = true;  // false after an OpenSSL failure: every later call reports INTERNAL
};

}  // namespace symscan::server
