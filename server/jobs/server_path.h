// Paths under the server's data root (SubmitJob.server_path).
#pragma once

#include <string>

#include "engine/core/status.h"

namespace symscan::server {

// Resolves `relative` (symlinks included) under `root`. INVALID_ARGUMENT for an absolute
// path or one that leaves the root (.., symlinks out); NOT_FOUND if the file does not exist;
// FAILED_PRECONDITION when no data root is configured.
StatusOr<std::string> ResolveUnderRoot(const std::string& root, const std::string& relative);

}  // namespace symscan::server
