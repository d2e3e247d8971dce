#include "server/jobs/server_path.h"

#include <filesystem>

namespace symscan::server {

StatusOr<std::string> ResolveUnderRoot(const std::string& root, const std::string& relative) {
  namespace fs = std::filesystem;
  if (root.empty()) return FailedPreconditionError("server_path: this server has no data root (--data-root)");
  if (relative.empty()) return InvalidArgumentError("server_path is empty");
  if (fs::path(relative).is_absolute())
    return InvalidArgumentError("server_path '" + relative + "' must be relative to the server's data root");
  std::error_code ec;
  const fs::path canon_root = fs::canonical(root, ec);
  if (ec) return FailedPreconditionError("the data root " + root + " is not accessible: " + ec.message());
  const fs::path full = fs::weakly_canonical(canon_root / relative, ec);
  if (ec) return InvalidArgumentError("server_path '" + relative + "': " + ec.message());
  const auto [r, f] = std::mismatch(canon_root.begin(), canon_root.end(), full.begin(), full.end());
  if (r != canon_root.end()) return InvalidArgumentError("server_path '" + relative + "' is outside the data root");
  if (!fs::is_regular_file(full, ec)) return NotFoundError("server_path '" + relative + "' is not a file under the data root");
  return full.string();
}

}  // namespace symscan::server
