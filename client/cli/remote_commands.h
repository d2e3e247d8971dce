// Remote commands of the symscan CLI, talking to symscan-server through the SDK:
// submit, watch, results, cancel, delete, list, status, health. Every one takes
// --server ADDR:PORT (env SYMSCAN_SERVER, default 127.0.0.1:50051) and --token T (env
// SYMSCAN_TOKEN). Machine-readable output goes to stdout, everything else to stderr.
#pragma once

namespace CLI {
class App;
}  // namespace CLI

namespace symscan::cli {

// Adds the subcommands with their typed options; a parsed subcommand runs and leaves its exit
// code (exit_codes.h) in `exit_code`, which must outlive `app`'s parse.
void AddRemoteCommands(CLI::App& app, int& exit_code);

}  // namespace symscan::cli
