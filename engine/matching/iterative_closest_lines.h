// Iterative Closest Lines (thesis 4.3.2, eq. 4.1-4.2): point-to-line alignment of two sets
// of line samples. Each source sample y is matched to its nearest target sample x; the
// residual is projected onto the target line's normal plane (n, b = t x n), so distances
// along the line cost nothing; weights are Gaussian in that distance. The rigid motion is
// solved by linearising the rotation (Mitra et al. 2004) and iterating. Correspondences whose
// tangents (after rotation), normals or curvatures disagree are rejected.
//
// Reflections: ICL refines `initial`, keeping its handedness (a reflection stays one).
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "engine/analysis/line_sample.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

struct IclOptions {
  double sigma = 0;                    // Gaussian weight of the point-to-line distance; > 0; eps_res (4.7.5)
  double max_distance_sigmas = 3;      // correspondences farther than this x sigma are dropped; > 0
  double max_tangent_angle_deg = 25;   // tangent mismatch rejection; (0, 90]
  double max_normal_angle_deg = 60;    // surface-normal mismatch rejection; (0, 180]
  std::optional<double> curvature_tolerance = std::nullopt;  // |kappa_x - kappa_y| rejection (1/length); unset = off
  int max_iterations = 30;             // >= 1
  // Candidate targets are a source sample's 4 nearest; with a radius > 0, only those within it
  // (a sample far from every line stops searching early). Lines are sampled about every eps_feat,
  // so max_distance + eps_feat loses no correspondence within max_distance. >= 0; 0 = unbounded.
  double candidate_radius = 0;
  // Stop when an update moves no source sample by more than convergence x sigma (bounded by the
  // samples' bounding sphere: |w x c + t| + |w| r). > 0.
  double convergence = 1e-7;
  Status Validate() const;
};

struct IclResult {
  RigidTransform transform;   // maps source into target
  double score = 0;           // sum of correspondence weights (thesis' matching score)
  std::size_t correspondences = 0;
  double rms_distance = 0;    // RMS point-to-line distance of the kept correspondences
  int iterations = 0;
};

// `target_tree` indexes the target samples' positions. Fails with FAILED_PRECONDITION when
// fewer than 3 correspondences survive.
StatusOr<IclResult> AlignLines(const std::vector<LineSample>& source, const std::vector<LineSample>& target,
                               const KdTree& target_tree, const RigidTransform& initial, const IclOptions& options);

// Solver that keeps the target's k-d tree for repeated alignments against the same target.
class IclSolver {
 public:
  explicit IclSolver(const std::vector<LineSample>& target);
  StatusOr<IclResult> Align(const std::vector<LineSample>& source, const RigidTransform& initial,
                            const IclOptions& options) const;

 private:
  const std::vector<LineSample>& target_;
  std::vector<Eigen::Vector3f> positions_;
  std::unique_ptr<KdTree> tree_;
};

}  // namespace symscan
