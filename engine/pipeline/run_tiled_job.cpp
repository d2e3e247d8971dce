#include "engine/pipeline/run_tiled_job.h"

#include <algorithm>
#include <chrono>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "engine/pipeline/detect_output.h"
#include "engine/pipeline/peak_memory.h"
#include "engine/pipeline/read_tile_detection.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {
namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Json TilesJson(const JobSpec& spec, const TiledJobPlan& p, const std::vector<TileDetectionFile>& tiles,
               const TileMergeStats& st, double merge_s, const Eigen::Vector3d& origin, OutputFrame frame) {
  Json j = Json::object();
  j["tile_size"] = spec.tiling.size;
  j["overlap"] = p.plan.overlap;
  j["overlap_derived"] = p.plan.overlap_derived;
  j["grid"] = Json::array({p.plan.grid.x(), p.plan.grid.y(), p.plan.grid.z()});
  j["count"] = p.plan.tiles.size();
  Json list = Json::array();
  for (std::size_t k = 0; k < tiles.size(); ++k) {
    Json t = TileJson(p.plan.tiles[k], origin, frame);
    t["points"] = tiles[k].detection.points.size();
    t["symmetries"] = tiles[k].detection.symmetries.size();
    std::size_t instances = 0;
    for (const auto& s : tiles[k].detection.symmetries) instances += s.instances.size();
    t["instances"] = instances;
    t["seconds"] = tiles[k].total_seconds;
    t["dir"] = "tiles/" + std::to_string(k);
    list.push_back(std::move(t));
  }
  j["tiles"] = std::move(list);
  Json m = Json::object();
  m["tile_symmetries"] = st.tile_symmetries;
  m["tile_instances"] = st.tile_instances;
  m["duplicates"] = st.duplicates;
  m["join_candidates"] = st.join_candidates;
  m["joins"] = st.joins;
  m["coincident"] = st.coincident;
  m["symmetries"] = st.symmetries;
  m["unsupported_labels"] = st.unsupported_labels;
  m["seconds"] = merge_s;
  j["merge"] = std::move(m);
  return j;
}

}  // namespace

StatusOr<TiledJobPlan> PrepareTiledJob(const ScanData& whole, const JobSpec& spec) {
  if (whole.mesh) return InvalidArgumentError("tile_size applies to point scans, not meshes");
  if (whole.cloud.size() < 50) return FailedPreconditionError("the scan has fewer than 50 points; nothing to tile");
  TiledJobPlan p;
  const FeaturesOptions& fo = spec.detect.features;
  if (fo.epsilon_res) {
    SYMSCAN_ASSIGN_OR_RETURN(p.epsilon_res, ChooseEpsilonRes(SamplingEstimate{}, fo.epsilon_res, fo.spacing_statistic));
  } else {
    // The whole scan's scales, as RunFeatures estimates them.
    const KdTree tree(whole.cloud.positions);
    SamplingEstimateOptions so = fo.sampling;
    so.seed = fo.seed;
    SYMSCAN_ASSIGN_OR_RETURN(p.sampling, EstimateSampling(whole.cloud, tree, so));
    SYMSCAN_ASSIGN_OR_RETURN(p.epsilon_res, ChooseEpsilonRes(p.sampling, std::nullopt, fo.spacing_statistic));
  }
  p.epsilon_feat = fo.epsilon_feat_factor * p.epsilon_res.value;
  SYMSCAN_ASSIGN_OR_RETURN(p.plan, PlanTiles(ComputeBounds(whole.cloud.positions), p.epsilon_feat, spec.tiling));
  for (const Tile& t : p.plan.tiles) p.tile_points.push_back(TilePoints(whole.cloud, t).size());
  spdlog::info("tiling: {} tiles ({} x {} x {}), tile size {:.4g}, overlap {:.4g}{}, eps_res {:.4g}", p.plan.tiles.size(),
               p.plan.grid.x(), p.plan.grid.y(), p.plan.grid.z(), spec.tiling.size, p.plan.overlap,
               p.plan.overlap_derived ? " (derived)" : "", p.epsilon_res.value);
  return p;
}

JobSpec TileJobSpec(const JobSpec& parent, const Tile& tile, double epsilon_res) {
  JobSpec s = parent;
  s.tiling.size = 0;
  s.tile = tile;
  s.detect.features.epsilon_res = epsilon_res;
  // A tile's mirror planes are its crop's, not the scan's: its instances keep their own maps.
  s.detect.reflection_snap.enabled = false;
  // A tile cuts the elements on its border, and a cut element matches no copy whole: cut at its
  // concave creases, its parts would pair with parts of whole copies and take points that the
  // tile holding the element whole labels as that element.
  s.detect.symmetry.segments.split_concave = false;
  return s;
}

StatusOr<JobOutcome> MergeTiledJob(ScanData whole, const JobSpec& spec, const TiledJobPlan& plan,
                                   const std::vector<std::string>& tile_dirs, const std::string& out_dir,
                                   FeaturesOutputInfo info, Progress& progress) {
  if (tile_dirs.size() != plan.plan.tiles.size())
    return InvalidArgumentError("MergeTiledJob: " + std::to_string(tile_dirs.size()) + " tile outputs for " +
                                std::to_string(plan.plan.tiles.size()) + " tiles");
  progress.start("merge_tiles");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<TileDetectionFile> files;
  std::vector<TileDetection> tiles;
  DetectResult r;
  FeaturesResult& f = r.features;
  f.cloud = std::move(whole.cloud);
  f.normals_estimated = true;
  f.cloud.normals.assign(f.cloud.size(), Eigen::Vector3f::Zero());
  std::vector<char> has_normal(f.cloud.size(), 0);
  for (std::size_t k = 0; k < tile_dirs.size(); ++k) {
    const Tile& tile = plan.plan.tiles[k];
    SYMSCAN_ASSIGN_OR_RETURN(TileDetectionFile file,
                             ReadTileDetection(tile_dirs[k], tile, TilePoints(f.cloud, tile), f.cloud.origin));
    // Normals of the owning tile; a neighbour's where the owner had none.
    const auto& pts = file.detection.points;
    if (file.normals.size() == pts.size())
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const bool owner = tile.InCore(f.cloud.positions[pts[i]]);
        if (owner || !has_normal[pts[i]]) f.cloud.normals[pts[i]] = file.normals[i], has_normal[pts[i]] = owner ? 2 : 1;
      }
    for (const auto& w : file.warnings) f.warnings.push_back("tile " + std::to_string(k) + ": " + w);
    files.push_back(std::move(file));
    if (progress.was_interrupted(static_cast<int>(50 * (k + 1) / tile_dirs.size()))) return CancelledError("MergeTiledJob: stopped");
  }
  for (auto& n : f.cloud.normals)
    if (n.squaredNorm() == 0) n = Eigen::Vector3f::UnitZ();
  tiles.reserve(files.size());
  for (auto& file : files) tiles.push_back(file.detection);
  SYMSCAN_ASSIGN_OR_RETURN(TileMergeResult merged,
                           MergeTileDetections(f.cloud, tiles, plan.epsilon_res.value, plan.epsilon_feat, spec.merge));
  tiles.clear();
  const double merge_s = Seconds(t0);
  progress.end();
  f.input_index.resize(f.cloud.size());
  for (std::size_t i = 0; i < f.input_index.size(); ++i) f.input_index[i] = static_cast<std::uint32_t>(i);
  f.source_index = std::move(whole.source_index);
  f.classification = std::move(whole.classification);
  f.sampling = plan.sampling;
  f.epsilon_res = plan.epsilon_res;
  f.epsilon_feat = plan.epsilon_feat;
  // Each stage summed over the tiles (CPU-independent work, wherever the tiles ran), then the merge.
  std::vector<StageTiming> parts;
  for (const TileDetectionFile& file : files)
    for (const StageTiming& st : file.timings) {
      auto it = std::find_if(parts.begin(), parts.end(), [&](const StageTiming& x) { return x.stage == st.stage; });
      if (it == parts.end()) parts.push_back(st);
      else it->seconds += st.seconds;
    }
  for (const StageTiming& st : parts) {
    if (st.stage == "symmetry_detection.inner_loop") r.detection.inner_loop_s = st.seconds;
    else if (st.stage == "symmetry_detection.validation") r.detection.validation_s = st.seconds;
    else if (st.stage == "symmetry_detection.refinement") r.detection.refinement_s = st.seconds;
    else if (st.stage == "symmetry_detection.completion") r.detection.completion_s = st.seconds;
    else if (st.stage == "symmetry_detection.gap_closing") r.detection.gap_closing_s = st.seconds;
    else if (st.stage == "symmetry_detection.segment_copies") r.detection.segments_s = st.seconds;
    else f.timings.push_back(st);
  }
  f.timings.push_back({"merge_tiles", merge_s});
  {
    const SymmetryDetection parts_of = r.detection;
    r.detection = std::move(merged.detection);
    r.detection.inner_loop_s = parts_of.inner_loop_s;
    r.detection.validation_s = parts_of.validation_s;
    r.detection.refinement_s = parts_of.refinement_s;
    r.detection.segments_s = parts_of.segments_s;
    r.detection.completion_s = parts_of.completion_s;
    r.detection.gap_closing_s = parts_of.gap_closing_s;
  }
  r.peak_memory_mb = PeakMemoryMb();
  spdlog::info("tiling: merged {} tile symmetries ({} instances, {} duplicates, {} joins) into {} symmetries in {:.2f} s",
               merged.stats.tile_symmetries, merged.stats.tile_instances, merged.stats.duplicates, merged.stats.joins,
               merged.stats.symmetries, merge_s);
  info.tiles = std::make_shared<const Json>(TilesJson(spec, plan, files, merged.stats, merge_s, f.cloud.origin, info.frame));
  SYMSCAN_RETURN_IF_ERROR(WriteDetectOutput(out_dir, r, spec.detect, info));
  JobOutcome out;
  out.kind = JobKind::kDetect;
  out.info = std::move(info);
  out.detect = std::move(r);
  return out;
}

StatusOr<JobOutcome> RunTiledJob(ScanData whole, const JobSpec& spec, const std::string& out_dir, FeaturesOutputInfo info,
                                 Progress& progress) {
  SYMSCAN_ASSIGN_OR_RETURN(const TiledJobPlan plan, PrepareTiledJob(whole, spec));
  std::vector<std::string> dirs;
  for (const Tile& tile : plan.plan.tiles) {
    const std::string dir = out_dir + "/tiles/" + std::to_string(tile.index);
    spdlog::info("tiling: tile {} of {} ({} points)", tile.index + 1, plan.plan.tiles.size(), plan.tile_points[tile.index]);
    const JobSpec ts = TileJobSpec(spec, tile, plan.epsilon_res.value);
    FeaturesOutputInfo ti = info;
    ti.read_seconds = 0;
    // The tile's points only (RunJobOnScan's own crop then keeps them all).
    SYMSCAN_RETURN_IF_ERROR(RunJobOnScan(CropScan(whole, TilePoints(whole.cloud, tile)), ts, dir, ti, progress).status());
    dirs.push_back(dir);
  }
  return MergeTiledJob(std::move(whole), spec, plan, dirs, out_dir, std::move(info), progress);
}

}  // namespace symscan
