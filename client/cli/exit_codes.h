// Exit codes of the symscan CLI, stable for scripts.
#pragma once

#include "engine/core/status.h"

namespace symscan::cli {

enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,       // the operation ran and failed (INTERNAL, FAILED_PRECONDITION, ...)
  kExitUsage = 2,         // bad command line or parameter (INVALID_ARGUMENT from options)
  kExitBadInput = 3,      // the input file is missing, malformed or unsupported
  kExitResources = 4,     // RESOURCE_EXHAUSTED (too large, out of memory, queue full)
  kExitUnavailable = 5,   // the server cannot be reached (UNAVAILABLE, DEADLINE_EXCEEDED) or is not serving
  kExitUnauthenticated = 6,  // the server refused the token (UNAUTHENTICATED, PERMISSION_DENIED)
  kExitCancelled = 130,   // interrupted (SIGINT/SIGTERM) or CANCELLED
};

// Maps a failed engine status to an exit code (input-file errors -> kExitBadInput).
int ExitCodeFor(const Status& status, bool from_input);

}  // namespace symscan::cli
