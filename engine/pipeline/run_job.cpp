#include "engine/pipeline/run_job.h"

#include <chrono>

#include <spdlog/spdlog.h>

#include <nlohmann/json.hpp>

#include "engine/io/read_scan.h"
#include "engine/pipeline/detect_output.h"
#include "engine/pipeline/run_tiled_job.h"

namespace symscan {

Status JobSpec::Validate() const {
  SYMSCAN_RETURN_IF_ERROR(read.Validate());
  SYMSCAN_RETURN_IF_ERROR(tiling.Validate());
  SYMSCAN_RETURN_IF_ERROR(merge.Validate());
  if ((tiling.size > 0 || tile) && kind != JobKind::kDetect) return InvalidArgumentError("tile_size applies to detect jobs only");
  if (tiling.size > 0 && tile) return InvalidArgumentError("a tile's job cannot be tiled again (tile_size with tile)");
  return kind == JobKind::kDetect ? detect.Validate() : detect.features.Validate();
}

namespace {

Eigen::Vector3d Vec(const Eigen::Vector3d& v, const Eigen::Vector3d& origin, OutputFrame frame) {
  return frame == OutputFrame::kInput ? Eigen::Vector3d(v + origin) : v;
}

StatusOr<JobOutcome> RunJobNamed(const std::string& input_path, const JobSpec& spec, const std::string& out_dir,
                                 Progress& progress) {
  progress.start("read");
  SYMSCAN_ASSIGN_OR_RETURN(JobInput in, ReadJobInput(input_path, spec));
  progress.end();
  return RunJobOnScan(std::move(in.scan), spec, out_dir, std::move(in.info), progress);
}

}  // namespace

StatusOr<JobInput> ReadJobInput(const std::string& input_path, const JobSpec& spec) {
  const auto t0 = std::chrono::steady_clock::now();
  JobInput in;
  SYMSCAN_ASSIGN_OR_RETURN(in.scan, ReadScan(input_path, spec.read));
  const ScanData& scan = in.scan;
  FeaturesOutputInfo& info = in.info;
  const std::string name = spec.input_name.empty() ? input_path : spec.input_name;
  info.input_path = name;
  info.format = scan.format;
  info.input_points = scan.cloud.size();
  info.dropped_non_finite = scan.dropped_non_finite;
  info.frame = spec.output_frame;
  info.read_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (scan.dropped_non_finite > 0) spdlog::warn("{}: dropped {} points with NaN/Inf coordinates", name, scan.dropped_non_finite);
  if (scan.cloud.empty() && !scan.mesh) {
    return InvalidArgumentError(name + " contains no usable points (" + std::to_string(scan.declared_points) +
                                " declared, " + std::to_string(scan.dropped_non_finite) + " non-finite)");
  }
  return in;
}

Json TileJson(const Tile& tile, const Eigen::Vector3d& origin, OutputFrame frame) {
  const auto v = [&](const Eigen::Vector3d& x) {
    const Eigen::Vector3d p = Vec(x, origin, frame);
    return Json::array({p.x(), p.y(), p.z()});
  };
  Json t = Json::object();
  t["index"] = tile.index;
  t["cell"] = Json::array({tile.cell.x(), tile.cell.y(), tile.cell.z()});
  t["core_min"] = v(tile.core_min);
  t["core_max"] = v(tile.core_max);
  t["min"] = v(tile.min);
  t["max"] = v(tile.max);
  return t;
}

StatusOr<JobOutcome> RunJobOnScan(ScanData scan, const JobSpec& spec, const std::string& out_dir, FeaturesOutputInfo info,
                                  Progress& progress) {
  if ((spec.tile || spec.tiling.size > 0) && scan.mesh)
    return InvalidArgumentError(info.input_path + " is a mesh; tile_size applies to point scans");
  if (progress.was_interrupted()) return CancelledError("RunJob: stopped");
  if (spec.tiling.size > 0) return RunTiledJob(std::move(scan), spec, out_dir, std::move(info), progress);
  if (spec.tile) {
    const std::vector<std::uint32_t> points = TilePoints(scan.cloud, *spec.tile);
    spdlog::info("{}: tile {} holds {} of {} points", info.input_path, spec.tile->index, points.size(), scan.cloud.size());
    scan = CropScan(scan, points);
    info.tile = std::make_shared<const Json>(TileJson(*spec.tile, scan.cloud.origin, info.frame));
  }
  JobOutcome out;
  out.kind = spec.kind;
  out.info = info;
  if (spec.kind == JobKind::kFeatures) {
    SYMSCAN_ASSIGN_OR_RETURN(out.features, RunFeatures(std::move(scan), spec.detect.features, progress));
    SYMSCAN_RETURN_IF_ERROR(WriteFeaturesOutput(out_dir, *out.features, out.info));
  } else if (spec.tile && scan.cloud.size() < 50) {
    // An almost empty tile (a corner of the bounding box the scan does not reach) has
    // nothing to detect; its output says so instead of failing the whole scan.
    out.detect = DetectResult{};
    out.detect->features.cloud = std::move(scan.cloud);
    if (!out.detect->features.cloud.has_normals())
      out.detect->features.cloud.normals.assign(out.detect->features.cloud.size(), Eigen::Vector3f::UnitZ());
    out.detect->features.input_index.resize(out.detect->features.cloud.size());
    for (std::size_t i = 0; i < out.detect->features.input_index.size(); ++i) out.detect->features.input_index[i] = static_cast<std::uint32_t>(i);
    out.detect->features.source_index = std::move(scan.source_index);
    out.detect->detection.point_symmetry.assign(out.detect->features.cloud.size(), -1);
    out.detect->detection.point_instance.assign(out.detect->features.cloud.size(), -1);
    out.detect->features.epsilon_res.value = spec.detect.features.epsilon_res.value_or(0);
    out.detect->features.epsilon_res.estimated = false;
    out.detect->features.warnings.push_back("the tile holds fewer than 50 points; nothing was detected in it");
    SYMSCAN_RETURN_IF_ERROR(WriteDetectOutput(out_dir, *out.detect, spec.detect, out.info));
  } else {
    SYMSCAN_ASSIGN_OR_RETURN(out.detect, RunDetect(std::move(scan), spec.detect, progress));
    SYMSCAN_RETURN_IF_ERROR(WriteDetectOutput(out_dir, *out.detect, spec.detect, out.info));
  }
  return out;
}


StatusOr<JobOutcome> RunJob(const std::string& input_path, const JobSpec& spec, const std::string& out_dir,
                            Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(spec.Validate());
  StatusOr<JobOutcome> out = RunJobNamed(input_path, spec, out_dir, progress);
  if (out.ok() || spec.input_name.empty() || spec.input_name == input_path) return out;
  // Messages name the input as its owner knows it (the server stores uploads under ids).
  std::string m = out.status().message();
  for (std::size_t at = m.find(input_path); at != std::string::npos; at = m.find(input_path, at + spec.input_name.size()))
    m.replace(at, input_path.size(), spec.input_name);
  return Status(out.status().code(), m);
}

}  // namespace symscan
