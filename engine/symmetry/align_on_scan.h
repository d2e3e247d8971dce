// Point-to-plane alignment of an urshape placement on the scan (beyond the thesis).
//
// A placement composed of measured relations (completion's maps between instances) or a
// multiple of a lattice step is a few cm off. Where the line features cannot align it (their
// normals follow the faces a scanner saw, which differ between stations), the scan can: a few
// hundred urshape points, mapped by T, pair with their nearest scan points whose normals agree,
// and a Gauss-Newton step (linearised about the samples' centre) minimises the distances to the
// points' tangent planes.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

// A voxel is flat when the mean of its points' unit normals is at least this long (shared by
// the alignment's sample choice and completion's non-flat voxels).
inline constexpr double kFlatNormalLength = 0.95;

struct ScanSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // urshape coordinates
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

struct ScanAlignmentOptions {
  int iterations = 8;                  // >= 1
  double reach = 0;                    // pairing radius, scan units; > 0
  double max_normal_angle_deg = 25;    // pairs whose normals differ more are dropped; (0, 180]
  std::size_t min_pairs = 12;          // fewer pairs in an iteration: no alignment; >= 6
  Status Validate() const;
};

// Samples of an urshape for alignment: its points (scan indices, with normals) on a grid of
// `voxel`, one per voxel (the point nearest the voxel's centroid, with its own normal: a face
// point, not a blend), non-flat voxels first (edges and corners fix the slide along a wall),
// then strided over the flat ones, at most `cap`. Deterministic (point order).
std::vector<ScanSample> AlignmentSamples(const PointCloud& cloud, const std::vector<std::uint32_t>& points, double voxel,
                                         std::size_t cap);

// The aligned placement from `initial`; unset when an iteration finds fewer than min_pairs
// pairs (the target is mostly occluded or elsewhere) or the system is singular.
StatusOr<std::optional<RigidTransform>> AlignOnScan(const PointCloud& cloud, const KdTree& tree,
                                                     const std::vector<ScanSample>& samples, const RigidTransform& initial,
                                                     const ScanAlignmentOptions& options);

}  // namespace symscan
