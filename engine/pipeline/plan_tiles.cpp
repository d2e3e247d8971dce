#include "engine/pipeline/plan_tiles.h"

#include <cmath>
#include <string>

namespace symscan {

Status TileOptions::Validate() const {
  if (!std::isfinite(size) || size < 0) return InvalidArgumentError("tile_size must be finite and >= 0 (0 = no tiling)");
  if (overlap && (!std::isfinite(*overlap) || *overlap < 0)) return InvalidArgumentError("tile_overlap must be finite and >= 0");
  if (overlap && size > 0 && *overlap > 4 * size)
    return InvalidArgumentError("tile_overlap must be at most 4 x tile_size (each tile would hold mostly its neighbours)");
  if (!(overlap_feat > 0 && overlap_feat <= 1000)) return InvalidArgumentError("tile_overlap_feat must be in (0, 1000]");
  if (!(min_overlap_fraction >= 0 && min_overlap_fraction <= 0.5))
    return InvalidArgumentError("tile_min_overlap_fraction must be in [0, 0.5]");
  if (max_tiles < 1 || max_tiles > 1'000'000) return InvalidArgumentError("max_tiles must be in [1, 1000000]");
  return Status::Ok();
}

bool Tile::InCore(const Eigen::Vector3f& p) const {
  const bool last[3] = {last_x, last_y, last_z};
  for (int a = 0; a < 3; ++a) {
    if (p[a] < core_min[a]) return false;
    if (last[a] ? p[a] > core_max[a] : p[a] >= core_max[a]) return false;
  }
  return true;
}

bool Tile::Contains(const Eigen::Vector3f& p) const {
  for (int a = 0; a < 3; ++a)
    if (p[a] < min[a] || p[a] > max[a]) return false;
  return true;
}

StatusOr<TilePlan> PlanTiles(const Bounds& bounds, double epsilon_feat, const TileOptions& options) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (options.size <= 0) return InvalidArgumentError("PlanTiles: tile_size is 0 (tiling is off)");
  if (!(bounds.min.array() <= bounds.max.array()).all()) return InvalidArgumentError("PlanTiles: the scan has no points");
  if (!options.overlap && !(epsilon_feat > 0 && std::isfinite(epsilon_feat)))
    return InvalidArgumentError("PlanTiles: eps_feat must be > 0 to derive the overlap");
  TilePlan plan;
  plan.overlap_derived = !options.overlap.has_value();
  plan.overlap = options.overlap.value_or(
      std::max(options.overlap_feat * epsilon_feat, options.min_overlap_fraction * options.size));
  const Eigen::Vector3d lo = bounds.min.cast<double>(), hi = bounds.max.cast<double>();
  const Eigen::Vector3d extent = hi - lo;
  // Counted in doubles first: a tiny tile size must not overflow the grid's ints.
  double per_axis[3], tiles = 1;
  for (int a = 0; a < 3; ++a) {
    per_axis[a] = extent[a] <= options.size ? 1.0 : std::ceil(extent[a] / options.size);
    tiles *= per_axis[a];
  }
  if (!(tiles <= options.max_tiles))
    return ResourceExhaustedError("PlanTiles: tile_size " + std::to_string(options.size) + " gives " +
                                  (tiles < 1e18 ? std::to_string(static_cast<long long>(tiles)) : std::string("more than 1e18")) + " tiles, more than max_tiles " +
                                  std::to_string(options.max_tiles) + "; choose a larger tile size");
  for (int a = 0; a < 3; ++a) plan.grid[a] = static_cast<int>(per_axis[a]);
  // Cells of equal size spanning the bounds exactly (no sliver tile at the far end).
  const Eigen::Vector3d step = extent.cwiseQuotient(plan.grid.cast<double>());
  for (int z = 0; z < plan.grid.z(); ++z)
    for (int y = 0; y < plan.grid.y(); ++y)
      for (int x = 0; x < plan.grid.x(); ++x) {
        Tile t;
        t.index = static_cast<int>(plan.tiles.size());
        t.cell = {x, y, z};
        for (int a = 0; a < 3; ++a) {
          t.core_min[a] = lo[a] + step[a] * t.cell[a];
          t.core_max[a] = t.cell[a] + 1 == plan.grid[a] ? hi[a] : lo[a] + step[a] * (t.cell[a] + 1);
          // An axis that is not split needs no padding: the core holds the whole extent.
          const double pad = plan.grid[a] > 1 ? plan.overlap : 0.0;
          t.min[a] = t.core_min[a] - pad;
          t.max[a] = t.core_max[a] + pad;
        }
        t.last_x = x + 1 == plan.grid.x();
        t.last_y = y + 1 == plan.grid.y();
        t.last_z = z + 1 == plan.grid.z();
        plan.tiles.push_back(t);
      }
  return plan;
}

std::vector<std::uint32_t> TilePoints(const PointCloud& cloud, const Tile& tile) {
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (tile.Contains(cloud.positions[i])) out.push_back(static_cast<std::uint32_t>(i));
  return out;
}

ScanData CropScan(const ScanData& scan, const std::vector<std::uint32_t>& points) {
  ScanData out;
  out.format = scan.format;
  out.declared_points = points.size();
  out.las = scan.las;
  const PointCloud& c = scan.cloud;
  out.cloud.origin = c.origin;
  out.cloud.scanner_position = c.scanner_position;
  out.cloud.positions.reserve(points.size());
  for (auto p : points) out.cloud.positions.push_back(c.positions[p]);
  if (c.has_normals())
    for (auto p : points) out.cloud.normals.push_back(c.normals[p]);
  if (c.has_intensity())
    for (auto p : points) out.cloud.intensity.push_back(c.intensity[p]);
  if (c.has_colors())
    for (auto p : points) out.cloud.colors.push_back(c.colors[p]);
  // Record indices of the input file, so a tile's labels.ply names the input's records.
  const bool mapped = scan.source_index.size() == c.size();
  for (auto p : points) out.source_index.push_back(mapped ? scan.source_index[p] : p);
  if (scan.classification.size() == c.size())
    for (auto p : points) out.classification.push_back(scan.classification[p]);
  for (const auto& [name, values] : scan.extra_properties) {
    if (values.size() != c.size()) continue;
    std::vector<float> v;
    v.reserve(points.size());
    for (auto p : points) v.push_back(values[p]);
    out.extra_properties.emplace_back(name, std::move(v));
  }
  return out;
}

}  // namespace symscan
