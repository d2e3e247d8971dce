#include "client/cli/engine_options.h"

#include <CLI/CLI.hpp>

#include "engine/pipeline/features_option_names.h"

namespace symscan::cli {
namespace {

// A choice the engine parses itself (ParseNormalsMode, ...): the CLI gives the engine's message.
template <typename T>
void AddParsedOption(CLI::App& command, const std::string& flags, T& target, StatusOr<T> (*parse)(const std::string&),
                     const char* default_name, const std::string& help) {
  const std::string name = flags.substr(0, flags.find(','));
  command
      .add_option_function<std::string>(
          flags,
          [&target, parse, name](const std::string& value) {
            StatusOr<T> parsed = parse(value);
            if (!parsed.ok()) throw CLI::ValidationError(name, parsed.status().message());
            target = *parsed;
          },
          help)
      ->default_str(default_name);
}

// Unsigned settings refuse a sign instead of wrapping "-1" around to 2^64 - 1.
CLI::Option* NonNegative(CLI::Option* option) { return option->check(CLI::NonNegativeNumber)->capture_default_str(); }

}  // namespace

void AddChoiceOption(CLI::App& command, const std::string& flags, const std::vector<std::string>& names,
                     std::size_t default_index, std::function<void(std::size_t)> select, const std::string& help) {
  const std::string name = flags.substr(0, flags.find(','));
  std::string type;
  for (const std::string& n : names) type += (type.empty() ? "" : "|") + n;
  command
      .add_option_function<std::string>(
          flags,
          [names, name, select = std::move(select)](const std::string& value) {
            for (std::size_t i = 0; i < names.size(); ++i)
              if (value == names[i]) return select(i);
            std::string accepted;
            for (std::size_t i = 0; i < names.size(); ++i)
              accepted += (i == 0 ? "'" : i + 1 == names.size() ? " or '" : ", '") + names[i] + "'";
            throw CLI::ValidationError(name, "must be " + accepted + ", got '" + value + "'");
          },
          help)
      ->type_name(type)
      ->default_str(names[default_index]);
}

void AddReadOptions(CLI::App& command, ReadOptions& read) {
  AddChoiceOption(command, "--non-finite", {"drop", "reject"}, read.non_finite == NonFinitePolicy::kReject ? 1 : 0,
                  [&read](std::size_t i) { read.non_finite = i == 1 ? NonFinitePolicy::kReject : NonFinitePolicy::kDrop; },
                  "points with NaN/Inf coordinates: dropped (and counted) or the file is refused");
  NonNegative(command.add_option("--max-points", read.max_points, "refuse files that declare more points (or vertices)"));
}

void AddFeaturesOptions(CLI::App& command, JobSpec& spec) {
  AddReadOptions(command, spec.read);
  FeaturesOptions& f = spec.detect.features;
  command.add_option("--epsilon-res", f.epsilon_res, "resolution eps_res in input units; every length derives from it")
      ->default_str("estimated: max(spacing, noise)");
  AddParsedOption(command, "--spacing-statistic,--spacing", f.spacing_statistic, &ParseSpacingStatistic,
                  SpacingStatisticName(f.spacing_statistic),
                  "auto|median|area-weighted|density: the spacing statistic behind an estimated eps_res");
  command.add_option("--threads", f.threads, "worker threads for TBB and OpenMP together; 0 = all cores")->capture_default_str();
  NonNegative(command.add_option("--seed", f.seed, "seed of every randomized choice (same seed, same output for any --threads)"));
  AddParsedOption(command, "--normals", f.normals, &ParseNormalsMode, NormalsModeName(f.normals),
                  "auto|estimate: the file's normals when it has them, or always estimated");
  AddParsedOption(command, "--mesh-lines", f.mesh_lines, &ParseMeshLinesMode, MeshLinesModeName(f.mesh_lines),
                  "exact|mls: meshes give exact crease/border/intersection lines, or MLS lines on their samples");
  command.add_flag("--mls-projection,--mls", f.mls_projection, "quadratic MLS projection of the points before line extraction");
  command.add_flag("--border-lines", f.border_lines,
                   "scans: also line samples where the sampled surface ends and turns away (one-sided thin parts)");
}

void AddDetectOptions(CLI::App& command, JobSpec& spec) {
  AddFeaturesOptions(command, spec);
  SymmetryDetectionOptions& s = spec.detect.symmetry;
  command.add_option("--max-outer", s.max_outer, "at most this many outer-loop rounds (a safety cap; see --max-failed-rounds)")
      ->capture_default_str();
  NonNegative(command.add_option("--min-points", s.min_points, "a symmetry must cover at least this many points"));
  command.add_option("--inner-trials,--trials", s.inner.trials, "RanSaC trials per inner loop")->capture_default_str();
  command.add_option("--candidates", s.candidates.candidates, "validated candidates per outer round")->capture_default_str();
  command.add_option("--min-match-score", s.inner.min_match_score, "sum of matched segment weights a base pair needs")
      ->capture_default_str();
  command.add_option("--max-failed-rounds", s.max_failed_rounds, "outer rounds in a row covering < --min-points that end the search")
      ->capture_default_str();
  command.add_option("--lattice-rounds", s.lattice.rounds, "symmetries sought under the found grid steps after the outer loop; 0 = off")
      ->capture_default_str();
  command.add_flag("--reconstruct", spec.detect.reconstruct, "also write reconstructed.ply (symmetry-enhanced)");
  NonNegative(command.add_option("--tile-size", spec.tiling.size,
                                 "split the scan into tiles of this edge length (input units), detect each, merge; 0 = one run"))
      ->capture_default_str();
  command.add_option("--tile-overlap", spec.tiling.overlap,
                     "padding per tile side in input units; at least the largest repeated element")
      ->default_str("max(12 eps_feat, 0.05 tile size)");
}

}  // namespace symscan::cli
