// Local (in-process) commands of the symscan CLI: features, detect, info, render.
#pragma once

namespace CLI {
class App;
}  // namespace CLI

namespace symscan::cli {

// Adds the subcommands, each with its typed options (engine_options.h); a parsed subcommand
// runs and leaves its exit code (exit_codes.h) in `exit_code`, which must outlive `app`'s parse.
void AddLocalCommands(CLI::App& app, int& exit_code);

}  // namespace symscan::cli
