// Support planes (beyond the thesis): the large planar regions of a scan that its elements
// stand on or sit in (a facade's wall, a glyph plate, a floor), found by region growing over a
// grid of cells, so that what is left falls apart into the elements themselves
// (engine/symmetry/segment_copies.h).
//
// The scan is put on cubic cells of `cell_res` x eps_res (PointCells). A cell is flat when the
// mean of its points' unit normals (signs aligned) is at least kFlatNormalLength long. Planar
// regions grow from flat cells over the 26-neighbourhood: a flat cell joins when its normal is
// within `max_angle_deg` of the region's mean normal and its centroid within `max_offset_res`
// x eps_res + 3 x noise of the region's plane. A region is support when it holds at least
// `min_area_fraction` of the scan's occupied cells (cells count area independently of how
// densely the scanner sampled it). A point is on a support plane when a cell within
// `reach_cells` steps of its own belongs to one and the point itself lies on that plane, within
// the offset tolerance: the band of mixed cells along an element's foot keeps only the
// element's points.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/spatial/sparse_voxel_grid.h"

namespace symscan {

// The points of a scan on a grid of cubic cells.
struct PointCells {
  double size = 0;                         // cell edge, scan units
  std::vector<std::int32_t> cell_of;       // per point: its cell
  std::vector<std::uint32_t> start;        // cell c's points are order[start[c] .. start[c + 1])
  std::vector<std::uint32_t> order;        // point indices grouped by cell
  std::vector<Eigen::Vector3i> index;      // per cell: its grid index (cells in index order)
  SparseVoxelGrid grid{1.0, -1};           // grid index -> cell id
  std::size_t cells() const { return index.size(); }
};

// `cell` > 0 (scan units); the cells come in lexicographic order of their index, so the same
// scan gives the same ids.
PointCells BuildPointCells(const std::vector<Eigen::Vector3f>& positions, double cell);

struct SupportPlaneOptions {
  double cell_res = 2.0;            // cell edge in eps_res; > 0
  double max_angle_deg = 10;        // (0, 45]
  double max_offset_res = 1.5;      // plus 3 x noise; > 0
  double min_area_fraction = 0.05;  // of the scan's occupied cells; (0, 1]
  // Points in cells within this many steps of a support region's cells are tested against its
  // plane (the mixed cells along an element's foot are not flat, so they join no region). [1, 3]
  int reach_cells = 2;
  Status Validate() const;
};

struct SupportPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  std::size_t cells = 0;
  std::size_t points = 0;           // points on it
};

struct SupportPlanes {
  std::vector<char> on_support;     // per point: 1 = on a support plane
  std::vector<SupportPlane> planes; // largest first
  std::size_t support_points = 0;
  std::size_t regions = 0;          // planar regions grown (support or not)
};

// `cloud` needs normals (FAILED_PRECONDITION otherwise); `cells` were built over its positions
// at options.cell_res x epsilon_res. INVALID_ARGUMENT for bad options or epsilon_res <= 0,
// CANCELLED when `progress` is stopped. Deterministic.
StatusOr<SupportPlanes> FindSupportPlanes(const PointCloud& cloud, const PointCells& cells, double epsilon_res,
                                          double noise, const SupportPlaneOptions& options,
                                          Progress& progress = NullProgress());

}  // namespace symscan
