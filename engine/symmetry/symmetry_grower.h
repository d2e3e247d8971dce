// SymmetryGrower: the region growing of geometric validation (thesis 4.4.1-4.4.3), one
// symmetry hypothesis at a time. Internal to engine/symmetry; ValidateSymmetry
// (geometric_validation.h) checks the inputs, screens the seed, grows, fills enclosed flat
// regions and applies the feature-evidence rule through it.
//
// The urshape lives on a sparse voxel grid of voxel_size_res x eps_res in the urshape frame
// (instance 0 = the scan frame). At each voxel every instance's plane of free points is fitted
// within r_comp, mapped back into the urshape frame and compared with a reference plane; a
// voxel where enough instances agree joins the urshape and each agreeing instance claims the
// points in its image of it.
//
// Not thread-safe: one grower per validation (its plane fits run in parallel inside).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <tbb/enumerable_thread_specific.h>

#include "engine/spatial/sparse_voxel_grid.h"
#include "engine/symmetry/geometric_validation.h"

namespace symscan {

class SymmetryGrower {
 public:
  // `index`, `claimed`, `options` and `progress` must outlive the grower. The inputs are checked
  // by ValidateSymmetry.
  SymmetryGrower(const ValidationIndex& index, const std::vector<std::int32_t>& claimed, const Eigen::Vector3d& reference,
                 const std::vector<RigidTransform>& transforms, double epsilon_res, const ValidationOptions& options,
                 Progress& progress);
  SymmetryGrower(const SymmetryGrower&) = delete;
  SymmetryGrower& operator=(const SymmetryGrower&) = delete;

  // Seed screening (ValidationOptions::seed_screen_fraction): when no voxel of the 5x5x5 seed
  // block passes the comparison, the instances that disagree with the urshape at too many of
  // them. Returns the transforms to validate instead, or nothing when all stay. No side effects.
  std::optional<std::vector<RigidTransform>> ScreenSeed();
  // Best-first growth from the seed block; returns Cancelled or ResourceExhausted (max_voxels).
  Status Grow();
  // Enclosed flat regions (ValidationOptions::fill_max_ratio) among the voxels growth stopped
  // at for being too far from non-flat geometry (enclosed_flat_fill.cpp).
  Status FillEnclosedRegions();
  // The validated symmetry, with the feature-evidence rule applied. Call once, last.
  ValidatedSymmetry Finish();

 private:
  struct Plane {
    bool hole = true;
    int claimed = 0;        // points in the sphere owned by an earlier symmetry (not used)
    double variation = 0;   // lambda_min / sum(lambda)
    double spread = 0;      // sqrt(lambda_min / n): the points' spread along the normal
    bool oriented = false;  // `normal` faces the way the points' normals do (oriented_planes)
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  };
  // kClaimed: no free geometry because an earlier symmetry owns it.
  enum class Verdict { kAccept, kCollision, kNoGeometry, kClaimed, kMismatch };

  bool IsFree(std::uint32_t j) const { return claimed_.empty() || claimed_[j] < 0; }
  // Plane of the free points among `found` (and instance `inst`'s own); `map` translates the
  // neighbour indices to scan indices (null: they are scan indices). `every`: of all points,
  // owned or not (the surface's own shape).
  Plane FitPoints(const std::vector<Neighbor>& found, const std::uint32_t* map, int inst, bool every) const;
  // FitPoints within `radius` of `centre`: from the thinned copy when it holds enough,
  // otherwise from every point (holes are judged at full resolution).
  Plane FitRadius(const Eigen::Vector3d& centre, int inst, double radius, bool every = false) const;
  Plane Fit(const Eigen::Vector3d& centre, int inst) const { return FitRadius(centre, inst, r_comp_); }
  bool FlatPlane(const Plane& p) const;
  // Flatness of the urshape's own geometry around c, in a smaller sphere than r_comp.
  bool IsFlat(const Eigen::Vector3d& c, const Plane& comp) const;
  // Whether an instance lands on a scan voxel owned by another (sets collided_).
  bool Collides(const Eigen::Vector3d& c);
  // Whether instance i's plane agrees with reference instance r's (both mapped back).
  bool Agrees(int r, int i) const;
  // Compares the instances at voxel v; `flat` is set unless kCollision / kNoGeometry. Sets
  // planes_, agree_ and agree_urshape_.
  Verdict Evaluate(const Eigen::Vector3i& v, bool& flat);
  // The voxel joins the urshape; each instance that agreed at it (agree_, from the evaluation
  // just made) claims its image. An outlier instance leaves its geometry there free.
  Status Accept(const Eigen::Vector3i& v, bool flat);
  // One enclosed-region flood from `seed`; accepts the region when it is closed.
  Status FloodRegion(const Eigen::Vector3i& seed, std::size_t max_region, double extent,
                     const std::vector<Eigen::Vector3d>& centres, SparseVoxelGrid& fill);
  Status CheckInterrupted();

  const ValidationIndex& index_;
  const PointCloud& cloud_;
  const KdTree& tree_;
  const std::vector<std::int32_t>& claimed_;
  const Eigen::Vector3d reference_;
  const std::vector<RigidTransform> transforms_;
  const double epsilon_res_;
  const ValidationOptions& o_;
  Progress& progress_;
  const KdTree* free_tree_;  // index_.free_tree when it was built from `claimed`, else null
  const bool oriented_;      // ValidationOptions::oriented_planes and the scan has normals

  // Derived sizes.
  const double cell_, r_comp_, cos_max_, max_offset_, r_flat_, flat_threshold_, noise_spread2_;
  const bool noise_dominates_;

  ValidatedSymmetry out_;
  int k_ = 0;  // instances, the identity included
  std::vector<RigidTransform> inverse_;
  SparseVoxelGrid urshape_;     // urshape frame: 1 = accepted, 0 = rejected/seen
  SparseVoxelGrid occupancy_;   // scan frame: instance owning the voxel
  SparseVoxelGrid flat_steps_;  // urshape frame: steps from non-flat accepted geometry
  LabelScratch point_instance_; // which instance claimed each point so far
  Eigen::Vector3i start_;       // the seed voxel
  // Query buffers per thread: with many instances a voxel's fits run in parallel.
  struct Buffers {
    std::vector<Neighbor> subset, full;
  };
  mutable tbb::enumerable_thread_specific<Buffers> buffers_;
  std::vector<Neighbor> nb_;
  // Per instance, at the last voxel evaluated.
  std::vector<Plane> planes_;
  std::vector<Eigen::Vector3d> normal_;
  std::vector<double> offset_;
  std::vector<char> agree_;          // with the reference plane
  std::vector<char> agree_urshape_;  // with instance 0's own plane
  int collided_[2] = {0, 0};         // the instance and the owner of the last collision
  std::vector<std::size_t> feature_support_;  // per instance: non-flat voxels it agreed at
  std::vector<Eigen::Vector3i> fill_seeds_;   // flat voxels that matched but were too far from non-flat geometry
  std::size_t processed_ = 0;
};

}  // namespace symscan
