// MeshVoxelGeometry: an exact triangle mesh on a voxel grid of side eps_s, for the discretised
// r-symmetry of thesis 5.2. The grid (OpenVDB, through SparseVoxelGrid) only says where the
// surface is and which voxels neighbour which (26-neighbourhood, the graph intrinsic
// distances are measured on); the geometry itself stays exact: each voxel lists the triangles
// and feature edges that pass through it, and Around() returns the plane equations of the
// triangles and the line equations of the feature edges within a radius of any point.
//
// Feature edges are edges whose faces do not all lie in one plane (creases above
// crease_angle_deg, folds, non-manifold branchings) and borders: edges whose coplanar faces lie
// on one side only, unless another face of that plane continues past them (pieces laid over
// each other at a seam, doubled triangles). Zero-area and sliver
// triangles (smallest altitude below sliver_ratio x longest edge) are left out (thesis 5.2:
// real-world models hold many) and so are the edges only they use.
//
// Coordinates are the mesh's own frame (TriangleMesh::vertices, relative to its origin).
// Immutable once built; concurrent const calls are safe.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "engine/core/progress.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"

namespace symscan {

struct MeshVoxelOptions {
  double voxel_size = 0;              // eps_s (mesh units), thesis 5.2: r / 4; > 0
  double crease_angle_deg = 1.0;      // planes of an edge's faces differing by more make it a feature; (0, 180)
  double sliver_ratio = 1e-5;         // smallest altitude / longest edge below this: left out; [0, 1)
  double angle_tolerance_deg = 0.05;  // two planes or lines are the same within this angle; (0, 10]
  // ... and within this distance (mesh units) at the point compared; 0 = 1e-5 x the bounding-box
  // diagonal (exact copies in single-precision vertices). >= 0.
  double offset_tolerance = 0;
  std::size_t max_voxels = 20'000'000;  // RESOURCE_EXHAUSTED beyond; >= 1
  Status Validate() const;
};

// A triangle's plane near a query point: unit `normal` (the winding's) and `point`, the foot
// of the query point on the plane. Planes compare unoriented.
struct LocalPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

// A feature edge's line near a query point: unit `direction` (sign arbitrary) and `point`, the
// foot of the query point on the line.
struct LocalLine {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
};

// The distinct planes and feature lines near one point.
struct LocalGeometry {
  std::vector<LocalPlane> planes;
  std::vector<LocalLine> lines;
  bool empty() const { return planes.empty() && lines.empty(); }
};

struct MeshVoxelStats {
  std::size_t triangles = 0;       // triangles kept
  std::size_t degenerate = 0;      // zero-area and sliver triangles left out
  std::size_t feature_edges = 0;   // border, crease and non-manifold edges
  std::size_t voxels = 0;          // occupied voxels
};

class MeshVoxelGeometry {
 public:
  // INVALID_ARGUMENT for bad options or non-finite vertices, FAILED_PRECONDITION for a mesh
  // without a usable triangle, RESOURCE_EXHAUSTED beyond max_voxels, CANCELLED when stopped.
  static StatusOr<MeshVoxelGeometry> Build(const TriangleMesh& mesh, const MeshVoxelOptions& options,
                                           Progress& progress = NullProgress());
  ~MeshVoxelGeometry();
  MeshVoxelGeometry(MeshVoxelGeometry&&) noexcept;
  MeshVoxelGeometry& operator=(MeshVoxelGeometry&&) noexcept;

  double voxel_size() const { return voxel_size_; }
  double angle_tolerance_rad() const { return angle_tolerance_; }
  double offset_tolerance() const { return offset_tolerance_; }  // resolved (never 0)
  const MeshVoxelStats& stats() const { return stats_; }
  Eigen::Vector3d bbox_min() const { return bbox_min_; }
  Eigen::Vector3d bbox_max() const { return bbox_max_; }

  // Occupied voxels, in a deterministic (sorted) order; ids index this list.
  std::size_t size() const { return voxels_.size(); }
  const Eigen::Vector3i& voxel(std::size_t id) const { return voxels_[id]; }
  Eigen::Vector3d Center(std::size_t id) const;
  Eigen::Vector3i IndexOf(const Eigen::Vector3d& p) const;
  // Id of the occupied voxel at `ijk`, or -1.
  std::int64_t Find(const Eigen::Vector3i& ijk) const;
  // Occupied 26-neighbours of voxel `id` (ids).
  const std::uint32_t* NeighboursBegin(std::size_t id) const { return neighbours_.data() + neighbour_start_[id]; }
  const std::uint32_t* NeighboursEnd(std::size_t id) const { return neighbours_.data() + neighbour_start_[id + 1]; }

  // Triangles kept (stats().triangles: the mesh's faces without the zero-area and sliver
  // ones, in face order), corners in the mesh's frame.
  std::size_t triangle_count() const { return triangles_.size(); }
  const std::array<Eigen::Vector3d, 3>& triangle(std::size_t t) const { return triangles_[t]; }
  // Triangles sampled in voxel `id` (indices for triangle(), ascending). A triangle with any
  // part in a voxel is listed there or in one of its occupied 26-neighbours (every point of a
  // triangle lies within 0.3 eps_s of one of its samples).
  const std::uint32_t* TrianglesBegin(std::size_t id) const { return voxel_triangles_.data() + triangle_start_[id]; }
  const std::uint32_t* TrianglesEnd(std::size_t id) const { return voxel_triangles_.data() + triangle_start_[id + 1]; }

  // Planes of the triangles and lines of the feature edges within `radius` of `p`, each once
  // (two within the tolerances at the point nearest `p` are one).
  LocalGeometry Around(const Eigen::Vector3d& p, double radius) const;
  // Whether every plane and line of `a`, mapped by `T`, has a partner in `b`.
  bool Covers(const LocalGeometry& a, const RigidTransform& T, const LocalGeometry& b) const;

 private:
  MeshVoxelGeometry();
  // Whether a triangle in the plane of `edge` covers the point just past it along `outward`.
  bool ContinuesAcross(const std::array<Eigen::Vector3d, 2>& edge, const Eigen::Vector3d& outward) const;
  double voxel_size_ = 0;
  double angle_tolerance_ = 0;
  double offset_tolerance_ = 0;
  Eigen::Vector3d bbox_min_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d bbox_max_ = Eigen::Vector3d::Zero();
  MeshVoxelStats stats_;
  std::vector<Eigen::Vector3i> voxels_;
  std::vector<std::size_t> neighbour_start_;
  std::vector<std::uint32_t> neighbours_;
  // Per voxel: the triangles and feature edges through it (CSR).
  std::vector<std::size_t> triangle_start_, edge_start_;
  std::vector<std::uint32_t> voxel_triangles_, voxel_edges_;
  std::vector<std::array<Eigen::Vector3d, 3>> triangles_;
  std::vector<Eigen::Vector3d> normals_;  // per triangle, unit
  std::vector<std::array<Eigen::Vector3d, 2>> edges_;
  struct Grid;
  std::unique_ptr<Grid> grid_;  // ijk -> id
};

// The similarity radius r of thesis 5.3.5: 1.6 % of the longest side of the mesh's bounding
// box (0 for an empty mesh).
double DefaultSimilarityRadius(const TriangleMesh& mesh);

}  // namespace symscan
