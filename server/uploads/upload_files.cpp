#include "server/uploads/upload_files.h"

#include <fcntl.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "server/logging/log_value.h"

#include "server/jobs/ids.h"

namespace symscan::server {
namespace fs = std::filesystem;
namespace {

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

std::string UploadFiles::ObjectKey(const UploadRecord& u) {
  std::string ext = u.file_name.substr(u.file_name.rfind('.') + 1);
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return "uploads/" + u.id + "." + ext;
}

namespace {
std::string ReadMarker(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return "";
  char buf[80] = {};
  const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  return std::string(buf, n);
}
Status WriteMarker(const std::string& path, const std::string& sha256) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return InternalError("cannot write " + path);
  const bool ok = std::fwrite(sha256.data(), 1, sha256.size(), f) == sha256.size();
  return std::fclose(f) == 0 && ok ? Status::Ok() : InternalError("cannot write " + path);
}
}  // namespace

StatusOr<std::string> UploadFiles::EnsureLocal(const UploadRecord& u) {
  const std::string path = DataPath(u);
  const std::string marker = path + ".sha256";
  std::shared_ptr<std::mutex> one;
  {
    std::lock_guard lock(fetch_mu_);
    auto& m = fetching_[u.id];
    if (!m) m = std::make_shared<std::mutex>();
    one = m;
  }
  std::lock_guard fetch_lock(*one);
  std::error_code ec;
  if (ReadMarker(marker) == u.sha256 && fs::file_size(path, ec) == u.total_size) return path;
  if (fs::exists(path, ec) && fs::file_size(path, ec) == u.total_size) {
    // A full-size copy without a marker (received before markers existed): check it once.
    SYMSCAN_ASSIGN_OR_RETURN(const std::string actual, Sha256File(path));
    if (actual == u.sha256) {
      SYMSCAN_RETURN_IF_ERROR(WriteMarker(marker, u.sha256));
      return path;
    }
  }
  if (!objects_) return NotFoundError("upload " + u.id + ": " + path + " is missing or holds other bytes");
  SYMSCAN_RETURN_IF_ERROR(objects_->GetFile(ObjectKey(u), path));
  // End to end: what object storage gave back is what the client sent.
  SYMSCAN_ASSIGN_OR_RETURN(const std::string actual, Sha256File(path));
  if (actual != u.sha256) {
    fs::remove(path, ec);
    return DataLossError("upload " + u.id + ": the bytes fetched from " + objects_->Describe() + " have sha256 " + actual +
                         ", the upload's is " + u.sha256);
  }
  SYMSCAN_RETURN_IF_ERROR(WriteMarker(marker, u.sha256));
  return path;
}

bool UploadFiles::Acquire(const std::string& id) {
  std::lock_guard lock(mu_);
  return busy_.insert(id).second;
}

void UploadFiles::Release(const std::string& id) {
  std::lock_guard lock(mu_);
  busy_.erase(id);
}

StatusOr<std::unique_ptr<UploadSession>> UploadFiles::Start(const std::string& id, const std::string& file_name,
                                                            std::uint64_t total_size, std::int64_t now_ms) {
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
  u.id = id.empty() ? NewId("u-") : id;
  u.file_name = file_name;
  u.total_size = total_size;
  u.create_time_ms = now_ms;
  if (!Acquire(u.id)) return AbortedError("upload " + u.id + " is being written by another stream; retry");
  const std::string path = DataPath(u);
  std::error_code ec;
  fs::remove(path + ".sha256", ec);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    Release(u.id);
    return Errno("UploadScan: cannot create", path);
  }
  std::unique_ptr<UploadSession> s(new UploadSession(*this, u, fd));
  SYMSCAN_RETURN_IF_ERROR(store_.CreateUpload(u));
  return s;
}

StatusOr<std::unique_ptr<UploadSession>> UploadFiles::Resume(const std::string& id) {
  SYMSCAN_ASSIGN_OR_RETURN(UploadRecord u, store_.GetUpload(id));
  if (u.complete) return FailedPreconditionError("upload " + id + " is already complete");
  if (!Acquire(id)) return AbortedError("upload " + id + " is being written by another stream; retry");
  const std::string path = DataPath(u);
  std::error_code ec;
  const auto held = fs::exists(path, ec) ? fs::file_size(path, ec) : 0;
  if (held < u.committed || !fs::exists(path, ec)) {
    // Another replica received the bytes so far and they are not here: start over.
    fs::remove(path + ".sha256", ec);
    const int fresh = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fresh >= 0) ::close(fresh);
    const std::uint64_t had = u.committed;
    Status reset = store_.SetUploadCommitted(id, 0);
    Release(id);
    SYMSCAN_RETURN_IF_ERROR(reset);
    spdlog::warn("upload={} event=restart committed={} reason=\"its bytes so far are on another replica\"", id, had);
    return AbortedError("upload " + id + ": its first " + std::to_string(had) +
                        " bytes were received by another replica and are not on this one; it starts over here "
                        "(QueryUpload now answers 0): resend from offset 0");
  }
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) {
    Release(id);
    return Errno("UploadScan: cannot open", path);
  }
  std::unique_ptr<UploadSession> s(new UploadSession(*this, u, fd));
  // Bytes past the committed offset were never acknowledged: drop them.
  if (::ftruncate(fd, static_cast<off_t>(u.committed)) != 0) return Errno("UploadScan: cannot truncate", path);
  SYMSCAN_RETURN_IF_ERROR(s->hash_.UpdateFromFile(path, u.committed));
  s->written_ = u.committed;
  return s;
}

UploadSession::~UploadSession() {
  if (written_ > record_.committed && !record_.complete) {
    if (Status s = Sync(); !s.ok()) spdlog::warn("upload={} event=sync_failed error={}", record_.id, LogValue(s.ToString()));
  }
  ::close(fd_);
  files_.Release(record_.id);
}

Status UploadSession::Append(std::uint64_t offset, std::string_view data) {
  if (offset != written_)
    return FailedPreconditionError("chunk.offset " + std::to_string(offset) + " != next offset " + std::to_string(written_) +
                                   " of upload " + record_.id + " (QueryUpload, then resume at the committed offset)");
  if (written_ + data.size() > record_.total_size)
    return ResourceExhaustedError("upload " + record_.id + " passes its declared size of " +
                                  std::to_string(record_.total_size) + " bytes");
  if (written_ + data.size() > files_.max_size_)
    return ResourceExhaustedError("upload " + record_.id + " passes the server's limit of " + std::to_string(files_.max_size_) +
                                  " bytes");
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t w = ::pwrite(fd_, data.data() + done, data.size() - done, static_cast<off_t>(offset + done));
    if (w < 0) {
      if (errno == EINTR) continue;
      return Errno("UploadScan: write error on", files_.DataPath(record_));
    }
    done += static_cast<std::size_t>(w);
  }
  SYMSCAN_RETURN_IF_ERROR(hash_.Update(data));
  written_ += data.size();
  if (written_ - record_.committed >= files_.sync_bytes_) return Sync();
  return Status::Ok();
}

Status UploadSession::Sync() {
  if (written_ == record_.committed) return Status::Ok();
  if (::fdatasync(fd_) != 0) return Errno("UploadScan: fdatasync failed on", files_.DataPath(record_));
  SYMSCAN_RETURN_IF_ERROR(files_.store_.SetUploadCommitted(record_.id, written_));
  record_.committed = written_;
  return Status::Ok();
}

Status UploadSession::Finish(const std::string& sha256) {
  if (written_ != record_.total_size)
    return FailedPreconditionError("upload " + record_.id + " has " + std::to_string(written_) + " of " +
                                   std::to_string(record_.total_size) + " bytes; send the rest before finish");
  SYMSCAN_RETURN_IF_ERROR(Sync());
  SYMSCAN_ASSIGN_OR_RETURN(const std::string actual, hash_.HexDigest());
  if (actual != sha256) {
    // The bytes are wrong somewhere; keeping them would only resume a corrupt file.
    if (::ftruncate(fd_, 0) == 0) {
      SYMSCAN_RETURN_IF_ERROR(files_.store_.SetUploadCommitted(record_.id, 0));
      record_.committed = 0;
      written_ = 0;
      SYMSCAN_RETURN_IF_ERROR(hash_.Reset());
    }
    return InvalidArgumentError("finish.sha256 " + sha256 + " does not match the uploaded bytes (sha256 " + actual +
                                "); upload " + record_.id + " was reset to empty");
  }
  if (files_.objects_) {
    // Shared object storage holds the upload before it counts as complete.
    Status put = files_.objects_->PutFile(UploadFiles::ObjectKey(record_), files_.DataPath(record_), actual);
    if (!put.ok()) return UnavailableError("upload " + record_.id + ": cannot store it in object storage (" + put.message() +
                                           "); send finish again");
  }
  SYMSCAN_RETURN_IF_ERROR(WriteMarker(files_.DataPath(record_) + ".sha256", actual));
  SYMSCAN_RETURN_IF_ERROR(files_.store_.CompleteUpload(record_.id, actual));
  record_.complete = true;
  record_.sha256 = actual;
  return Status::Ok();
}

}  // namespace symscan::server
