#include "engine/pipeline/read_tile_detection.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "engine/io/json.h"
#include "engine/io/read_scan.h"

namespace symscan {
namespace {

StatusOr<SymmetrySource> SourceFromName(const std::string& name) {
  for (SymmetrySource s : {SymmetrySource::kSegmentCopies, SymmetrySource::kOuterLoop, SymmetrySource::kOuterRunnerUp, SymmetrySource::kLattice,
                           SymmetrySource::kLatticeRunnerUp, SymmetrySource::kMirror, SymmetrySource::kDeferredGlobal})
    if (name == SymmetrySourceName(s)) return s;
  return DataLossError("unknown found_by '" + name + "'");
}

const std::vector<float>* Column(const ScanData& scan, const std::string& name) {
  for (const auto& [n, v] : scan.extra_properties)
    if (n == name) return &v;
  return nullptr;
}

StatusOr<TileDetectionFile> Read(const std::string& dir, const Tile& tile, std::vector<std::uint32_t> points,
                                 const Eigen::Vector3d& origin) {
  TileDetectionFile out;
  TileDetection& d = out.detection;
  d.tile = tile;
  std::ifstream in(dir + "/result.json", std::ios::binary);
  if (!in) return DataLossError("cannot open " + dir + "/result.json");
  std::stringstream text;
  text << in.rdbuf();
  const Json j = Json::parse(text.str(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) return DataLossError(dir + "/result.json is not JSON");
  const Json& o = j.at("input").at("origin");
  const Eigen::Vector3d tile_origin(o.at(0).get<double>(), o.at(1).get<double>(), o.at(2).get<double>());
  if ((tile_origin - origin).norm() > 1e-9 * (1 + origin.norm()))
    return DataLossError(dir + "/result.json: the tile's origin differs from the scan's");
  for (const auto& [stage, seconds] : j.at("timings_s").items()) {
    if (!seconds.is_number()) continue;
    if (stage == "total") out.total_seconds = seconds.get<double>();
    else if (stage != "read") out.timings.push_back({stage, seconds.get<double>()});
  }
  for (const auto& w : j.at("warnings")) out.warnings.push_back(w.get<std::string>());
  ReadOptions ro;
  ro.origin = origin;
  ro.keep_extra_properties = true;
  for (const auto& js : j.at("symmetries")) {
    TileSymmetry s;
    s.score = js.at("score").get<double>();
    s.urshape_voxels = js.at("urshape_voxels").get<std::size_t>();
    SYMSCAN_ASSIGN_OR_RETURN(s.found_by, SourceFromName(js.at("found_by").get<std::string>()));
    for (const auto& ji : js.at("instances")) {
      const Json& m = ji.at("transform_local");
      if (!m.is_array() || m.size() != 16) return DataLossError(dir + "/result.json: a transform is not 16 numbers");
      Eigen::Matrix4d t;
      for (int k = 0; k < 16; ++k) t(k / 4, k % 4) = m.at(k).get<double>();
      SYMSCAN_ASSIGN_OR_RETURN(RigidTransform rt, RigidTransform::FromMatrix(t, 1e-4));
      s.instances.push_back(rt);
    }
    const std::string file = dir + "/" + js.at("urshape_file").get<std::string>();
    SYMSCAN_ASSIGN_OR_RETURN(ScanData u, ReadScan(file, ro));
    s.urshape = std::move(u.cloud);
    d.symmetries.push_back(std::move(s));
  }
  SYMSCAN_ASSIGN_OR_RETURN(ScanData labels, ReadScan(dir + "/labels.ply", ro));
  if (labels.cloud.size() != points.size())
    return DataLossError(dir + "/labels.ply holds " + std::to_string(labels.cloud.size()) + " points, the tile " +
                         std::to_string(points.size()));
  const std::vector<float>* sym = Column(labels, "scalar_symmetry");
  const std::vector<float>* inst = Column(labels, "scalar_instance");
  if (sym == nullptr || inst == nullptr) return DataLossError(dir + "/labels.ply has no scalar_symmetry/scalar_instance");
  d.point_symmetry.resize(points.size());
  d.point_instance.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    d.point_symmetry[i] = static_cast<std::int32_t>(std::lround((*sym)[i]));
    d.point_instance[i] = static_cast<std::int32_t>(std::lround((*inst)[i]));
  }
  out.normals = std::move(labels.cloud.normals);
  d.points = std::move(points);
  return out;
}

}  // namespace

StatusOr<TileDetectionFile> ReadTileDetection(const std::string& dir, const Tile& tile, std::vector<std::uint32_t> points,
                                              const Eigen::Vector3d& origin) {
  try {
    return Read(dir, tile, std::move(points), origin);
  } catch (const std::exception& e) {
    return DataLossError("ReadTileDetection: " + dir + "/result.json: " + e.what());
  }
}

}  // namespace symscan
