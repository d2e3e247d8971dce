// PlanTiles: splits a scan's bounding box into a grid of overlapping tiles, for scans bigger
// than one detection run should be (a city block). Each tile is a core box (the grid cell)
// padded by `overlap` on every side; the cores partition the scan, so every point has exactly
// one owning tile, and an element up to `overlap` wide that touches a core lies whole inside
// that tile's padded box. Axes whose extent is at most `size` are not split (a street scan is
// tiled along the ground, not in height). CropToTile takes a tile's points.
//
// The overlap must be at least the largest repeated element expected. Unset, it is
// `overlap_feat` x eps_feat (a few eps_feat plus a margin, as element sizes scale with the
// feature scale), and never less than `min_overlap_fraction` of the tile size.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/status.h"
#include "engine/io/scan_data.h"

namespace symscan {

struct TileOptions {
  double size = 0;                     // --tile-size: core edge length, input units; 0 = no tiling
  std::optional<double> overlap;       // --tile-overlap: padding per side, input units; unset = derived
  double overlap_feat = 12.0;          // derived overlap in eps_feat; (0, 1000]
  double min_overlap_fraction = 0.05;  // derived overlap at least this x size; [0, 0.5]
  int max_tiles = 4096;                // a plan with more tiles is refused; [1, 1000000]
  Status Validate() const;
};

struct Tile {
  int index = 0;                                    // row-major over the grid (x fastest)
  Eigen::Vector3i cell = Eigen::Vector3i::Zero();   // grid position
  Eigen::Vector3d core_min = Eigen::Vector3d::Zero(), core_max = Eigen::Vector3d::Zero();  // local frame
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();            // core + overlap
  bool InCore(const Eigen::Vector3f& p) const;  // core boxes are half-open except at the scan's far faces
  bool Contains(const Eigen::Vector3f& p) const;
  bool last_x = false, last_y = false, last_z = false;  // the core's far face is closed (the scan's bound)
};

struct TilePlan {
  std::vector<Tile> tiles;
  Eigen::Vector3i grid = Eigen::Vector3i::Ones();  // tiles per axis
  double overlap = 0;                               // padding used, input units
  bool overlap_derived = false;
};

// `bounds` in the cloud's local frame; `epsilon_feat` (> 0) for the derived overlap.
// INVALID_ARGUMENT for bad options or empty bounds; RESOURCE_EXHAUSTED past max_tiles.
StatusOr<TilePlan> PlanTiles(const Bounds& bounds, double epsilon_feat, const TileOptions& options);

// Indices (ascending) of the cloud's points inside `tile`'s padded box.
std::vector<std::uint32_t> TilePoints(const PointCloud& cloud, const Tile& tile);

// The scan restricted to `points` (indices into scan.cloud, ascending): positions and every
// per-point attribute, in that order; origin, format and scanner position kept. Point scans
// only (a mesh's vertices are not its samples).
ScanData CropScan(const ScanData& scan, const std::vector<std::uint32_t>& points);

}  // namespace symscan
