// FindElementaryDockingSites: the elementary docking sites and dockers of one rigid motion T
// (thesis 5.1.2-5.1.3), on the voxels of a MeshVoxelGeometry.
//
// The primary non-symmetric regions are the connected components (26-neighbourhood) of the
// voxels outside xi_r(T); the secondary ones those outside xi_r(T^-1), which is T(xi_r(T)).
// A primary region's docking site is the layer of r-symmetric voxels around it. A primary and
// a secondary region depend on each other when T carries the primary's site onto the
// secondary's border; the connected components of that dependency graph are the elementary
// operations: all primary regions of a component form the primary docker, all secondary ones
// the secondary docker, and their r-symmetric borders the primary and secondary sites.
// A component is kept when both sites cut the model in two (something remains outside each
// docker and its site).
//
// Each operation op_{alpha,T} replaces the secondary docker with T(primary docker). It is
// classified by containment (thesis 5.1.2): insert when the secondary docker lies inside the
// primary one, delete when the primary lies inside the secondary, replace otherwise. Its
// collision check counts the voxels of T(primary docker) that land on the remaining geometry
// further than `clearance_voxels` from the secondary site (thesis 5.1.2, "collision
// avoidance"). The secondary operations are those of T^-1: run it with the two symmetries
// swapped.
//
// Voxel ids are those of the geometry; every list is sorted. Pure function of its inputs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/grammar/mesh_voxel_geometry.h"
#include "engine/grammar/r_symmetry.h"

namespace symscan {

struct DockingSiteOptions {
  // Share of a docker's voxels allowed outside the other docker when testing containment
  // (voxel quantisation at the sites); [0, 0.5).
  double containment_tolerance = 0.05;
  std::size_t min_docker_voxels = 1;  // smaller primary dockers are dropped; >= 1
  double clearance_voxels = 2;        // T(docker) this close to the secondary site meets it there; [0, 10]
  // T(primary site) depends on a secondary region within this many voxel steps (the two sides
  // are quantised on the same grid at different offsets); [1, 10].
  int link_voxels = 2;
  Status Validate() const;
};

enum class ShapeOperationType { kInsert, kDelete, kReplace };
const char* ShapeOperationTypeName(ShapeOperationType type);  // "insert", "delete", "replace"

struct ElementaryOperation {
  std::vector<std::uint32_t> primary_docker;    // D_alpha
  std::vector<std::uint32_t> secondary_docker;  // D_T(alpha)
  std::vector<std::uint32_t> primary_site;      // alpha: r-symmetric voxels around D_alpha
  std::vector<std::uint32_t> secondary_site;    // T(alpha): r-symmetric (under T^-1) voxels around D_T(alpha)
  ShapeOperationType type = ShapeOperationType::kReplace;
  std::size_t collisions = 0;                   // voxels of T(D_alpha) on the remaining geometry
  bool is_colliding() const { return collisions > 0; }
};

struct DockingSiteResult {
  std::vector<ElementaryOperation> operations;  // ordered by their primary docker's first voxel
  std::size_t primary_regions = 0;              // components outside xi_r(T)
  std::size_t secondary_regions = 0;            // components outside xi_r(T^-1)
  std::size_t not_cutting = 0;                  // components whose sites do not cut the model in two
};

// `forward` = xi_r(T) and `backward` = xi_r(T^-1) on `geometry` (RSymmetrySolver::Compute).
// INVALID_ARGUMENT for bad options or symmetries of another geometry's size.
StatusOr<DockingSiteResult> FindElementaryDockingSites(const MeshVoxelGeometry& geometry, const RigidTransform& T,
                                                       const RSymmetry& forward, const RSymmetry& backward,
                                                       const DockingSiteOptions& options = {});

}  // namespace symscan
