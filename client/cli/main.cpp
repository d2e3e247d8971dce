// symscan: the command-line tool. Wires subcommands to their implementations.
#include <cstdio>
#include <string>
#include <vector>

#include "client/cli/exit_codes.h"
#include "client/cli/local_commands.h"
#include "client/cli/remote_commands.h"

namespace {

void Usage() {
  std::fprintf(stderr,
               "usage: symscan COMMAND [options]\n\n"
               "local commands:\n"
               "  detect INPUT --out DIR     partial symmetries: urshapes, instances, labels (result.json)\n"
               "  features INPUT --out DIR   extract MLS feature lines, feature graph and bases\n"
               "  info INPUT [--json]        print what a scan or mesh file holds (LAS: header, VLRs, CRS, classes)\n"
               "  render BASE [OVERLAY...] --out IMG.png [--view front|back|top|side|iso] [--width PX]\n"
               "                             [--color-by PROPERTY]   render points/lines to a PNG\n\n"
               "features options:\n"
               "  --epsilon-res E     resolution (input units); default: max(spacing, noise), estimated\n"
               "  --spacing S         auto|median|area-weighted|density: spacing statistic for epsilon_res (default auto)\n"
               "  --threads N         worker threads for TBB and OpenMP (0 = all cores)\n"
               "  --seed S            seed for randomized sampling orders (default 1)\n"
               "  --non-finite P      drop|reject points with NaN/Inf coordinates (default drop)\n"
               "  --max-points N      refuse files declaring more points (default 1e9)\n"
               "  --normals M         auto (use file normals) | estimate (default auto)\n"
               "  --mesh-lines M      exact (crease/border/intersection lines) | mls (default exact)\n"
               "  --mls               quadratic MLS projection before line extraction\n"
               "  --output-frame F    input (absolute double positions, transforms in input coordinates) | local\n"
               "                      (float32 relative to input.origin) (default input)\n"
               "  --quiet             no progress output\n"
               "  --log-level L       trace|debug|info|warn|error (default info)\n\n"
               "detect options (all of the above, plus):\n"
               "  --max-outer N       outer-loop rounds (default 200); lattice search may add --lattice-rounds more\n"
               "  --min-points N      a symmetry must cover N points (default 1000)\n"
               "  --trials N          inner RanSaC trials (default 100)\n"
               "  --candidates N      validated candidates per outer round (default 5)\n"
               "  --min-match-score S line-matching score a base pair needs (default 10)\n"
               "  --max-failed-rounds N  outer rounds in a row covering < min-points that end the search (default 8)\n"
               "  --lattice-rounds N  symmetries sought under the found grid steps after the outer loop; 0 = off (default 24)\n"
               "  --reconstruct       also write reconstructed.ply (symmetry-enhanced)\n"
               "  --labels-las FILE   LAS input: also write a LAS 1.4 copy with symmetry and instance as Extra Bytes\n"
               "  --no-global-reflections  skip the mirror planes of the whole scan (result.json global_reflections)\n\n"
               "remote commands (--server ADDR:PORT or SYMSCAN_SERVER, default 127.0.0.1:50051;\n"
               "                 --token T or SYMSCAN_TOKEN):\n"
               "  submit INPUT [options]     upload INPUT (resumable) and queue a job; prints the job id on stdout\n"
               "         --server-path P     instead of INPUT: a file under the server's data root\n"
               "         --kind K            detect|features (default detect)\n"
               "         --priority N        higher runs first (default 0)\n"
               "         --idempotency-key K resubmitting with the same key returns the same job\n"
               "         plus every features/detect option above\n"
               "  watch JOB                  follow progress; exits 0 exactly when the job succeeded\n"
               "  results JOB --out DIR      download the job's output directory (as `detect --out DIR`); resumable\n"
               "  status JOB                 first line: queued|running|succeeded|failed|cancelled, then details\n"
               "  list [--state S] [--page-size N]  one job per line: id, state, kind, percent, input\n"
               "  cancel JOB                 cancel a queued or running job\n"
               "  delete JOB                 delete a finished job and its stored results\n"
               "  health [--service NAME]    prints SERVING (exit 0) or NOT_SERVING (exit 5)\n\n"
               "exit codes: 0 ok, 1 failure, 2 usage, 3 bad input file (or unknown job), 4 resources,\n"
               "            5 server unavailable, 6 not authenticated, 130 cancelled\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    Usage();
    return symscan::cli::kExitUsage;
  }
  const std::string cmd = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  // Every subcommand takes --help (and -h): the usage of all of them.
  for (const std::string& a : args) {
    if (a == "--help" || a == "-h") {
      Usage();
      return symscan::cli::kExitOk;
    }
  }
  if (cmd == "features") return symscan::cli::RunFeaturesCommand(args);
  if (cmd == "detect") return symscan::cli::RunDetectCommand(args);
  if (cmd == "info") return symscan::cli::RunInfoCommand(args);
  if (cmd == "render") return symscan::cli::RunRenderCommand(args);
  if (symscan::cli::IsRemoteCommand(cmd)) return symscan::cli::RunRemoteCommand(cmd, args);
  if (cmd == "help" || cmd == "--help" || cmd == "-h") {
    Usage();
    return symscan::cli::kExitOk;
  }
  std::fprintf(stderr, "symscan: unknown command '%s'\n", cmd.c_str());
  Usage();
  return symscan::cli::kExitUsage;
}
