#include "engine/io/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace symscan {

AtomicFile::AtomicFile(std::string path, std::string writer)
    : path_(std::move(path)), tmp_(path_ + ".tmp"), writer_(std::move(writer)) {}

AtomicFile::~AtomicFile() {
  if (file_ != nullptr) {
    std::fclose(file_);
    if (!direct_) std::remove(tmp_.c_str());
  }
}

Status AtomicFile::Open() {
  // A path that is a device or a pipe (/dev/null, /dev/stdout, a FIFO) is written in place: a
  // rename would replace the node with a regular file.
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path_, ec);
  direct_ = !ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st) && !std::filesystem::is_directory(st);
  const std::string& target = direct_ ? path_ : tmp_;
  file_ = std::fopen(target.c_str(), "wb");
  if (file_ == nullptr) return InternalError(writer_ + ": cannot create " + target + ": " + std::strerror(errno));
  return Status::Ok();
}

Status AtomicFile::Write(std::string_view bytes) {
  if (file_ == nullptr) return FailedPreconditionError(writer_ + ": " + tmp_ + " is not open");
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    return InternalError(writer_ + ": write failed for " + tmp_ + ": " + std::strerror(errno));
  }
  return Status::Ok();
}

Status AtomicFile::Commit() {
  if (file_ == nullptr) return FailedPreconditionError(writer_ + ": " + tmp_ + " is not open");
  if (direct_) {
    const bool ok = std::fflush(file_) == 0;
    const int err = errno;
    std::fclose(file_);
    file_ = nullptr;
    if (!ok) return InternalError(writer_ + ": cannot write " + path_ + ": " + std::strerror(err));
    return Status::Ok();
  }
  const bool ok = std::fflush(file_) == 0 && fsync(fileno(file_)) == 0;
  const int err = errno;
  std::fclose(file_);
  file_ = nullptr;
  if (!ok) {
    std::remove(tmp_.c_str());
    return InternalError(writer_ + ": cannot flush " + tmp_ + ": " + std::strerror(err));
  }
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) {
    std::remove(tmp_.c_str());
    return InternalError(writer_ + ": cannot rename " + tmp_ + " to " + path_ + ": " + ec.message());
  }
  return Status::Ok();
}

Status WriteFileAtomically(const std::string& path, std::string_view bytes, const std::string& writer) {
  AtomicFile f(path, writer);
  SYMSCAN_RETURN_IF_ERROR(f.Open());
  SYMSCAN_RETURN_IF_ERROR(f.Write(bytes));
  return f.Commit();
}

Status WriteTextFile(const std::string& path, std::string_view text) {
  return WriteFileAtomically(path, text, "WriteTextFile");
}

}  // namespace symscan
