// The engine settings of the symscan CLI: typed CLI11 options bound to a JobSpec. Each flag is
// the setting's one name with dashes (--inner-trials <-> parameters.inner_trials <-> result.json
// "inner_trials"; docs/api.md), its default is read from the engine's option structs, and
// `--help` lists it with that default. Bounds are the engine's alone: commands call
// JobSpec::Validate() after parsing, so a refusal reads as the service's does.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "engine/pipeline/run_job.h"

namespace CLI {
class App;
}  // namespace CLI

namespace symscan::cli {

// --non-finite, --max-points: every command that reads a scan.
void AddReadOptions(CLI::App& command, ReadOptions& read);

// The read options, then --epsilon-res, --spacing-statistic (alias --spacing), --threads,
// --seed, --normals, --mesh-lines, --mls-projection (alias --mls).
void AddFeaturesOptions(CLI::App& command, JobSpec& spec);

// AddFeaturesOptions, then --max-outer, --min-points, --inner-trials (alias --trials),
// --candidates, --min-match-score, --max-failed-rounds, --lattice-rounds, --reconstruct.
void AddDetectOptions(CLI::App& command, JobSpec& spec);

// --flag NAME for a choice the engine has no parser for: NAME is one of `names`, shown in
// --help with names[default_index] as the default, and `select(i)` gets the index of the one
// given. A bad name reads as the engine's parsers do: "--view: must be 'front' or 'top', got 'x'".
void AddChoiceOption(CLI::App& command, const std::string& flags, const std::vector<std::string>& names,
                     std::size_t default_index, std::function<void(std::size_t)> select, const std::string& help);

}  // namespace symscan::cli
