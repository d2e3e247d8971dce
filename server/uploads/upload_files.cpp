#include "server/uploads/upload_files.h"

#include "server/util/sha256.h"

#include <fcntl.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

namespace symscan::server {
namespace {

std::string NewUploadId() {
  static std::mutex mu;
  static std::mt19937_64 rng{std::random_device{}()};
  std::lock_guard lock(mu);
  char buf[24];
  std::snprintf(buf, sizeof buf, "u-%016llx", static_cast<unsigned long long>(rng()));
  return buf;
}

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

Status Errno(const std::string& what, const std::string& path) {
  const int e = errno;
  const std::string m = what + " " + path + ": " + std::strerror(e);
  if (e == ENOSPC || e == EDQUOT) return ResourceExhaustedError(m);
  if (e == ENOENT) return NotFoundError(m);
  return InternalError(m);
}

}  // namespace

std::string UploadFiles::DataPath(const UploadRecord& u) const {
  std::string ext = u.file_name.substr(u.file_name.rfind('.') + 1);
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return dir_ + "/" + u.id + "." + ext;
}

bool UploadFiles::Acquire(const std::string& id) {
  std::lock_guard lock(mu_);
  return busy_.insert(id).second;
}

void UploadFiles::Release(const std::string& id) {
  std::lock_guard lock(mu_);
  busy_.erase(id);
}

StatusOr<UploadRecord> UploadFiles::Start(const std::string& id, const std::string& file_name, std::uint64_t total_size,
                                          std::int64_t now_ms) {
  if (id.size() > 64) return InvalidArgumentError("start.upload_id is longer than 64 characters");
  for (char ch : id)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_')
      return InvalidArgumentError("start.upload_id '" + id + "' may only contain A-Z a-z 0-9 - _");
  if (file_name.empty() || file_name.find('/') != std::string::npos || file_name == "." || file_name == ".." ||
      file_name.find('.') == std::string::npos || file_name.back() == '.' || file_name.size() > 255)
    return InvalidArgumentError("start.file_name '" + file_name + "' must be a plain file name with an extension (scan.ply)");
  if (total_size > max_size_)
    return ResourceExhaustedError("start.total_size " + std::to_string(total_size) + " bytes exceeds the server's upload limit of " +
                                  std::to_string(max_size_) + " bytes");
  UploadRecord u;
  u.id = id.empty() ? NewUploadId() : id;
  u.file_name = file_name;
  u.total_size = total_size;
  u.create_time_ms = now_ms;
  {
    const std::string path = DataPath(u);
    Fd f{::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644)};
    if (f.fd < 0) return Errno("UploadScan: cannot create", path);
  }
  SYMSCAN_RETURN_IF_ERROR(store_.CreateUpload(u));
  Acquire(u.id);
  return u;
}

StatusOr<UploadRecord> UploadFiles::Resume(const std::string& id) {
  SYMSCAN_ASSIGN_OR_RETURN(UploadRecord u, store_.GetUpload(id));
  if (u.complete) return FailedPreconditionError("upload " + id + " is already complete");
  if (!Acquire(id)) return FailedPreconditionError("upload " + id + " is being written by another stream");
  const std::string path = DataPath(u);
  // Bytes past the committed offset were never acknowledged: drop them.
  if (::truncate(path.c_str(), static_cast<off_t>(u.committed)) != 0) {
    Release(id);
    return Errno("UploadScan: cannot truncate", path);
  }
  return u;
}

Status UploadFiles::Append(UploadRecord& u, std::uint64_t offset, std::string_view data) {
  if (offset != u.committed)
    return FailedPreconditionError("chunk.offset " + std::to_string(offset) + " != committed offset " +
                                   std::to_string(u.committed) + " of upload " + u.id + " (QueryUpload, then resume there)");
  if (u.committed + data.size() > u.total_size)
    return ResourceExhaustedError("upload " + u.id + " passes its declared size of " + std::to_string(u.total_size) + " bytes");
  if (u.committed + data.size() > max_size_)
    return ResourceExhaustedError("upload " + u.id + " passes the server's limit of " + std::to_string(max_size_) + " bytes");
  const std::string path = DataPath(u);
  Fd f{::open(path.c_str(), O_WRONLY | O_CLOEXEC)};
  if (f.fd < 0) return Errno("UploadScan: cannot open", path);
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t w = ::pwrite(f.fd, data.data() + done, data.size() - done, static_cast<off_t>(offset + done));
    if (w < 0) {
      if (errno == EINTR) continue;
      return Errno("UploadScan: write error on", path);
    }
    done += static_cast<std::size_t>(w);
  }
  if (::fdatasync(f.fd) != 0) return Errno("UploadScan: fdatasync failed on", path);
  SYMSCAN_RETURN_IF_ERROR(store_.SetUploadCommitted(u.id, u.committed + data.size()));
  u.committed += data.size();
  return Status::Ok();
}

Status UploadFiles::Finish(UploadRecord& u, const std::string& sha256) {
  if (u.committed != u.total_size)
    return FailedPreconditionError("upload " + u.id + " has " + std::to_string(u.committed) + " of " +
                                   std::to_string(u.total_size) + " bytes; send the rest before finish");
  SYMSCAN_ASSIGN_OR_RETURN(std::string actual, Sha256File(DataPath(u)));
  if (actual != sha256) {
    // The bytes are wrong somewhere; keeping them would only resume a corrupt file.
    if (::truncate(DataPath(u).c_str(), 0) == 0) {
      SYMSCAN_RETURN_IF_ERROR(store_.SetUploadCommitted(u.id, 0));
      u.committed = 0;
    }
    return InvalidArgumentError("finish.sha256 " + sha256 + " does not match the uploaded bytes (sha256 " + actual +
                                "); upload " + u.id + " was reset to empty");
  }
  SYMSCAN_RETURN_IF_ERROR(store_.CompleteUpload(u.id, actual));
  u.complete = true;
  u.sha256 = actual;
  return Status::Ok();
}

}  // namespace symscan::server
