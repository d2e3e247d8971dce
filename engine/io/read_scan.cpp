#include "engine/io/read_scan.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "engine/io/las_reader.h"
#include "engine/io/mesh_readers.h"
#include "engine/io/pcd_reader.h"
#include "engine/io/ply_reader.h"
#include "engine/io/xyz_reader.h"

namespace symscan {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

class MappedFile {
 public:
  ~MappedFile() {
    if (addr_ != nullptr && addr_ != MAP_FAILED) munmap(addr_, size_);
    if (fd_ >= 0) close(fd_);
  }
  Status Open(const std::string& path) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) {
      const int e = errno;
      if (e == ENOENT) return NotFoundError("ReadScan: no such file: " + path);
      return InvalidArgumentError("ReadScan: cannot open " + path + ": " + std::strerror(e));
    }
    struct stat st{};
    if (fstat(fd_, &st) != 0) return InternalError("ReadScan: cannot stat " + path);
    if (S_ISDIR(st.st_mode)) return InvalidArgumentError("ReadScan: " + path + " is a directory, not a scan file");
    size_ = static_cast<std::size_t>(st.st_size);
    if (size_ == 0) return InvalidArgumentError("ReadScan: " + path + " is empty (0 bytes)");
    addr_ = mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd_, 0);
    if (addr_ == MAP_FAILED) return InternalError("ReadScan: cannot map " + path + ": " + std::strerror(errno));
    madvise(addr_, size_, MADV_SEQUENTIAL);
    return Status::Ok();
  }
  std::string_view view() const { return {static_cast<const char*>(addr_), size_}; }

 private:
  int fd_ = -1;
  void* addr_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace

bool IsScanFileName(std::string_view name) {
  const std::size_t dot = name.rfind('.');
  if (dot == std::string_view::npos || name.find('/', dot) != std::string_view::npos) return false;
  const std::string ext = Lower(std::string(name.substr(dot)));
  const std::string_view all = kScanExtensions;
  std::size_t at = 0;
  while (at < all.size()) {
    const std::size_t end = std::min(all.find(' ', at), all.size());
    if (all.substr(at, end - at) == ext) return true;
    at = end + 1;
  }
  return false;
}

StatusOr<ScanData> ReadScanFromMemory(std::string_view data, const std::string& name, const ReadOptions& options) {
  if (data.empty()) return InvalidArgumentError("ReadScan: " + name + " is empty (0 bytes)");
  if (options.max_points == 0) return InvalidArgumentError("ReadScan: max_points must be >= 1");
  const std::string ext = Lower(std::filesystem::path(name).extension().string());
  if (data.substr(0, 4) == "ply\n" || data.substr(0, 5) == "ply\r\n") return ReadPly(data, name, options);
  if (data.substr(0, 4) == "LASF") return ReadLas(data, name, options);
  if (ext == ".ply") return ReadPly(data, name, options);
  if (ext == ".las") return ReadLas(data, name, options);
  if (ext == ".laz") {
    return UnimplementedError("ReadScan: " + name + " is LAZ (compressed LAS); decompress it to .las first");
  }
  if (ext == ".pcd" || data.substr(0, 1) == "#" || data.substr(0, 7) == "VERSION") {
    if (ext == ".pcd" || data.find("\nFIELDS") != std::string_view::npos) return ReadPcd(data, name, options);
  }
  if (ext == ".obj") return ReadObj(data, name, options);
  if (ext == ".off" || data.substr(0, 3) == "OFF") return ReadOff(data, name, options);
  if (ext == ".stl") return ReadStl(data, name, options);
  if (ext == ".pts") return ReadXyz(data, name, true, options);
  if (ext == ".xyz" || ext == ".txt" || ext == ".asc" || ext == ".csv") return ReadXyz(data, name, false, options);
  return InvalidArgumentError("ReadScan: cannot tell the format of " + name + " (supported: " + kScanExtensions + ")");
}

StatusOr<ScanData> ReadScan(const std::string& path, const ReadOptions& options) {
  MappedFile file;
  SYMSCAN_RETURN_IF_ERROR(file.Open(path));
  try {
    return ReadScanFromMemory(file.view(), path, options);
  } catch (const std::bad_alloc&) {
    return ResourceExhaustedError("ReadScan: out of memory reading " + path);
  } catch (const std::exception& e) {
    return InternalError(std::string("ReadScan: ") + e.what() + " reading " + path);
  }
}

}  // namespace symscan
