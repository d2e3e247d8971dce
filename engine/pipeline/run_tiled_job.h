// Tiled detection (JobSpec::tiling): a scan bigger than one detection run should be is split
// into overlapping tiles (plan_tiles.h), each tile is detected as a job of its own
// (JobSpec::tile, on any worker), and the tiles' outputs are merged into one output for the
// whole scan (merge_tile_detections.h): one symscan.result/1 with labels for every input
// point, each element type one symmetry across the tiles, no instance twice.
//
// The scales are the whole scan's: eps_res is estimated once on the whole scan (or taken
// from the options) and given to every tile, so tiles agree on eps_feat, the voxel size and
// the overlap.
//
// Local runs (RunJob with tiling.size > 0) do it all in-process: PrepareTiledJob, RunJob of
// each tile into OUT/tiles/<index>/, MergeTiledJob into OUT. The server runs the same steps
// with each tile a child job (server/jobs/job_runner.h).
#pragma once

#include <string>
#include <vector>

#include "engine/pipeline/merge_tile_detections.h"
#include "engine/pipeline/plan_tiles.h"
#include "engine/pipeline/run_job.h"

namespace symscan {

struct TiledJobPlan {
  TilePlan plan;
  EpsilonResChoice epsilon_res;
  double epsilon_feat = 0;
  SamplingEstimate sampling;
  std::vector<std::size_t> tile_points;  // per tile
};

// The tiles of `whole` (a point scan; INVALID_ARGUMENT for a mesh) under spec.tiling.
StatusOr<TiledJobPlan> PrepareTiledJob(const ScanData& whole, const JobSpec& spec);

// The spec of tile `tile`'s job: the parent's, restricted to the tile, at the whole scan's
// eps_res, not tiled again.
JobSpec TileJobSpec(const JobSpec& parent, const Tile& tile, double epsilon_res);

// Merges the tile jobs' outputs (`tile_dirs`, one per tile of `plan`, in order) into `out_dir`
// for the whole scan. `info` describes the whole input (as RunJob fills it).
StatusOr<JobOutcome> MergeTiledJob(ScanData whole, const JobSpec& spec, const TiledJobPlan& plan,
                                   const std::vector<std::string>& tile_dirs, const std::string& out_dir,
                                   FeaturesOutputInfo info, Progress& progress = NullProgress());

// In-process: prepare, every tile into out_dir/tiles/<index>/, merge.
StatusOr<JobOutcome> RunTiledJob(ScanData whole, const JobSpec& spec, const std::string& out_dir, FeaturesOutputInfo info,
                                 Progress& progress = NullProgress());

}  // namespace symscan
