// Proto Parameters <-> the engine's JobSpec (run_job.h). At submission the spec is checked by
// the engine's own JobSpec::Validate() (and again when the engine starts), so the service and
// the CLI refuse a value with the same words; a bad field is INVALID_ARGUMENT naming it as the
// client wrote it: "parameters.max_outer must be in [1, 100000], got 0".
#pragma once

#include "engine/pipeline/run_job.h"
#include "symscan/v1/symscan.pb.h"

namespace symscan::server {

// `max_threads` caps parameters.threads (0 or unset = the cap itself); `max_points` is the
// server's limit, which parameters.max_points may lower but not raise.
StatusOr<JobSpec> ToJobSpec(v1::JobKind kind, const v1::Parameters& parameters, int max_threads,
                            std::uint64_t max_points);

// A tile (plan_tiles.h) as its child job's parameters.tile, and back (INVALID_ARGUMENT for a
// malformed one: wrong vector lengths, non-finite bounds, min > max).
v1::Tile ToProtoTile(const Tile& tile);
StatusOr<Tile> FromProtoTile(const v1::Tile& tile);

}  // namespace symscan::server
