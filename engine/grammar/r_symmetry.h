// Discretised r-symmetry xi_r(T) of a mesh under one rigid motion T (thesis 5.1.1, 5.2).
//
// A voxel is symmetric under T (xi(T)) when the geometry near its centre c and near T(c) is
// the same under T, compared exactly: every triangle plane and feature-edge line within
// `comparison_radius` voxels of c, mapped by T, has a partner near T(c), and every one near
// T(c), mapped back by T^-1, has one near c. The partner side looks `hysteresis_voxels`
// further, so that geometry just at the edge of the comparison ball does not decide the
// outcome by rounding. A mesh border matches only a border, so x ~ T(x) (same local
// topology) holds with the geometry. xi_r(T) is xi(T) eroded by r: a voxel is r-symmetric when
// no voxel that is not symmetric lies within intrinsic distance r of it, measured on the graph
// of occupied 26-neighbour voxels (thesis 5.2; ErodeOnVoxelGraph).
//
// The symmetric region is underestimated by at most a voxel (thesis 5.2: eps_s = r / 4).
// RSymmetrySolver keeps the per-voxel geometry at the voxel centres for many transformations
// of one mesh. Thread-safe for concurrent const calls; each call runs in parallel inside.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/grammar/mesh_voxel_geometry.h"

namespace symscan {

struct RSymmetryOptions {
  double r = 0;                          // similarity radius (mesh units), thesis 5.1.1; > 0
  double comparison_radius_voxels = 0.8660254037844386;  // sqrt(3)/2: the ball holds the voxel; (0, 4]
  double hysteresis_voxels = 0.25;       // the partner ball is this much wider; [0, 2]
  Status Validate() const;
};

struct RSymmetry {
  std::vector<std::uint8_t> symmetric;    // per voxel of the geometry: 1 in xi(T)
  std::vector<std::uint8_t> r_symmetric;  // per voxel: 1 in xi_r(T)
  std::size_t symmetric_count = 0;
  std::size_t r_symmetric_count = 0;
};

// Erodes `in` (per voxel, 1 = in the set) on the 26-neighbour graph of `geometry`: a voxel
// stays when it is in the set and every voxel within graph distance `radius` (edge lengths
// eps_s x 1, sqrt 2, sqrt 3) is too. Multi-source Dijkstra from the voxels outside the set,
// cut off beyond `radius`.
std::vector<std::uint8_t> ErodeOnVoxelGraph(const MeshVoxelGeometry& geometry, const std::vector<std::uint8_t>& in,
                                            double radius);

class RSymmetrySolver {
 public:
  // INVALID_ARGUMENT for bad options; CANCELLED when stopped.
  static StatusOr<RSymmetrySolver> Create(const MeshVoxelGeometry& geometry, const RSymmetryOptions& options,
                                          Progress& progress = NullProgress());
  const MeshVoxelGeometry& geometry() const { return *geometry_; }
  const RSymmetryOptions& options() const { return options_; }
  // xi(T) and xi_r(T). CANCELLED when stopped.
  StatusOr<RSymmetry> Compute(const RigidTransform& T, Progress& progress = NullProgress()) const;

 private:
  RSymmetrySolver(const MeshVoxelGeometry& geometry, const RSymmetryOptions& options)
      : geometry_(&geometry), options_(options) {}
  const MeshVoxelGeometry* geometry_;
  RSymmetryOptions options_;
  std::vector<LocalGeometry> near_;  // per voxel: within the comparison radius of its centre
  std::vector<LocalGeometry> wide_;  // per voxel: within the partner radius
};

// One transformation, without keeping the solver.
StatusOr<RSymmetry> ComputeRSymmetry(const MeshVoxelGeometry& geometry, const RigidTransform& T,
                                     const RSymmetryOptions& options, Progress& progress = NullProgress());

}  // namespace symscan
