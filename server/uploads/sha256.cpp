#include "server/uploads/sha256.h"

#include <fcntl.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

namespace symscan::server {
namespace {

constexpr std::size_t kBlockBytes = 1 << 20;

std::string Hex(const unsigned char* d, unsigned n) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s(2 * n, '0');
  for (unsigned i = 0; i < n; ++i) {
    s[2 * i] = kDigits[d[i] >> 4];
    s[2 * i + 1] = kDigits[d[i] & 15];
  }
  return s;
}

Status OpenSslError(const char* call) { return InternalError(std::string("Sha256: OpenSSL ") + call + " failed"); }

// Closes a file descriptor at scope exit.
struct FdCloser {
  int fd;
  ~FdCloser() { ::close(fd); }
};

}  // namespace

void Sha256Hasher::CtxFree::operator()(EVP_MD_CTX* ctx) const { EVP_MD_CTX_free(ctx); }

Sha256Hasher::Sha256Hasher() : ctx_(EVP_MD_CTX_new()) { ok_ = Reset().ok(); }

Status Sha256Hasher::Reset() {
  ok_ = ctx_ != nullptr && EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr) == 1;
  return ok_ ? Status::Ok() : OpenSslError("EVP_DigestInit_ex");
}

Status Sha256Hasher::Update(std::string_view data) {
  if (!ok_) return OpenSslError("EVP_DigestInit_ex");
  if (EVP_DigestUpdate(ctx_.get(), data.data(), data.size()) != 1) {
    ok_ = false;
    return OpenSslError("EVP_DigestUpdate");
  }
  return Status::Ok();
}

Status Sha256Hasher::UpdateFromFile(const std::string& path, std::uint64_t bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return NotFoundError("Sha256Hasher: cannot open " + path + ": " + std::strerror(errno));
  const FdCloser closer{fd};
  std::vector<char> buf(kBlockBytes);
  while (bytes > 0) {
    const ssize_t got = ::read(fd, buf.data(), std::min<std::uint64_t>(buf.size(), bytes));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return DataLossError("Sha256Hasher: " + path + " is shorter than its committed size");
    SYMSCAN_RETURN_IF_ERROR(Update(std::string_view(buf.data(), static_cast<std::size_t>(got))));
    bytes -= static_cast<std::uint64_t>(got);
  }
  return Status::Ok();
}

StatusOr<std::string> Sha256Hasher::HexDigest() const {
  if (!ok_) return OpenSslError("EVP_DigestInit_ex");
  // Finalising consumes a context: finalise a copy so that hashing can continue.
  const std::unique_ptr<EVP_MD_CTX, CtxFree> copy(EVP_MD_CTX_new());
  if (!copy || EVP_MD_CTX_copy_ex(copy.get(), ctx_.get()) != 1) return OpenSslError("EVP_MD_CTX_copy_ex");
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned n = 0;
  if (EVP_DigestFinal_ex(copy.get(), md, &n) != 1) return OpenSslError("EVP_DigestFinal_ex");
  return Hex(md, n);
}

StatusOr<std::string> Sha256Hex(std::string_view data) {
  Sha256Hasher h;
  SYMSCAN_RETURN_IF_ERROR(h.Update(data));
  return h.HexDigest();
}

StatusOr<std::string> Sha256File(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return NotFoundError("Sha256File: " + path + " not found");
    return InternalError("Sha256File: cannot open " + path + ": " + std::strerror(errno));
  }
  const FdCloser closer{fd};
  Sha256Hasher h;
  std::vector<char> buf(kBlockBytes);
  for (;;) {
    const ssize_t got = ::read(fd, buf.data(), buf.size());
    if (got < 0) {
      if (errno == EINTR) continue;
      return InternalError("Sha256File: read error on " + path + ": " + std::strerror(errno));
    }
    if (got == 0) break;
    SYMSCAN_RETURN_IF_ERROR(h.Update(std::string_view(buf.data(), static_cast<std::size_t>(got))));
  }
  return h.HexDigest();
}

}  // namespace symscan::server
