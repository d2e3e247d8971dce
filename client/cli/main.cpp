// symscan: the command-line tool. Wires the subcommands to CLI11 and maps parse errors to exit codes.
#include <CLI/CLI.hpp>

#include <iostream>
#include <string>

#include "client/cli/exit_codes.h"
#include "client/cli/local_commands.h"
#include "client/cli/remote_commands.h"

int main(int argc, char** argv) {
  CLI::App app{"symscan: partial symmetry detection in 3D scans, locally or on symscan-server", "symscan"};
  app.require_subcommand(1);
  app.footer(
      "Remote commands talk to --server ADDR:PORT (or SYMSCAN_SERVER, default 127.0.0.1:50051) with --token T\n"
      "(or SYMSCAN_TOKEN). `symscan COMMAND --help` lists a command's options with their defaults.\n\n"
      "exit codes: 0 ok, 1 failure, 2 usage, 3 bad input file (or unknown job), 4 resources,\n"
      "            5 server unavailable, 6 not authenticated, 130 cancelled");
  int exit_code = symscan::cli::kExitOk;
  symscan::cli::AddLocalCommands(app, exit_code);
  symscan::cli::AddRemoteCommands(app, exit_code);
  app.add_subcommand("help", "print this help")->callback([] { throw CLI::CallForHelp(); });
  if (argc < 2) {
    std::cerr << app.help();
    return symscan::cli::kExitUsage;
  }
  const std::string command = argv[1];
  if (command.rfind("-", 0) != 0 && app.get_subcommands([&](CLI::App* c) { return c->get_name() == command; }).empty()) {
    std::cerr << "symscan: unknown command '" << command << "'\n\n" << app.help();
    return symscan::cli::kExitUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? symscan::cli::kExitOk : symscan::cli::kExitUsage;
  }
  return exit_code;
}
