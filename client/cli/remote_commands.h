// Remote commands of the symscan CLI, talking to symscan-server through the SDK:
// submit, watch, results, cancel, delete, list, status, health. Every one takes
// --server ADDR:PORT (env SYMSCAN_SERVER, default 127.0.0.1:50051) and --token T (env
// SYMSCAN_TOKEN). Machine-readable output goes to stdout, everything else to stderr.
#pragma once

#include <string>
#include <vector>

namespace symscan::cli {

// Returns the process exit code (see exit_codes.h).
int RunRemoteCommand(const std::string& command, const std::vector<std::string>& args);
bool IsRemoteCommand(const std::string& command);

}  // namespace symscan::cli
