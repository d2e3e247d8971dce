// CompleteInstances (beyond the thesis): after the decomposition, each symmetry's urshape is
// tried under the maps between instances of every symmetry found (relations, reflections
// included, and lattice steps), applied to each of its instances. A facade repeats one grid
// across element types, but balconies sit on some bays only: a balcony two bays and a floor
// away from every balcony found is reached by no step of the balcony symmetry, while the
// window symmetry relates the two bays.
//
// A mapped instance T is added where
//  - the urshape's reference lands on unclaimed scan geometry away from the known instances,
//  - B0's lines match there: LineMatcher::Align from T (ICL, growth, ICL; a composed map is a
//    few cm off) scores at least the inner loop's min_match_score and moves the reference by
//    less than a voxel, and T becomes the aligned transform (a symmetry from the lattice search
//    has no B0 and skips this), and
//  - the scan reproduces the urshape: at most `max_claimed` of the urshape's voxels (voxel =
//    the validation's) land on claimed points, and of the others at least `min_support` have
//    an unclaimed scan point within a voxel of T(voxel centroid) whose normal is within the
//    validation's angle of T(voxel normal), counted over all of them and over the non-flat ones
//    (frames, reveals: a flat wall matches any flat urshape part). An urshape's margin often
//    reaches into claimed neighbours.
// Candidates are judged in parallel, round by round (a round's new instances are mapped in the
// next); claims then go in candidate order, so the result does not depend on the thread count.
// It then claims the unclaimed points that map back into (or within 0.1 voxel of) an urshape
// voxel, and keeps them if they are at least `min_instance_fraction` of the first instance's
// points. Runs after the greedy decomposition, so it only adds instances on what no symmetry
// explains.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"
#include "engine/symmetry/ransac_inner_loop.h"

namespace symscan {

struct CompletionOptions {
  std::size_t max_line_scores = 512;  // line scores tried per symmetry; 0 = off
  // Two placements of one target whose rotations differ by less than this are one (a target is
  // tried once per orientation); (0, 45].
  double same_turn_deg = 5.0;
  double min_support = 0.6;           // (0, 1]
  double max_claimed = 0.5;           // [0, 1]
  double min_instance_fraction = 0.25;  // [0, 1)
  // A composed map is a few cm off: a coarse ICL with this x the ICL sigma aligns B0's lines
  // first (LineMatcher::Align). >= 1; 1 = none.
  double coarse_alignment = 3;
  // Then point-to-plane ICP of at most scan_alignment_voxels urshape voxel centroids onto the
  // scan (non-flat voxels first), this many iterations; 0 = off. A placement neither the lines
  // nor the scan align within a voxel is dropped. >= 0; voxels >= 12.
  int scan_alignment_iterations = 8;
  std::size_t scan_alignment_voxels = 256;
  // Screen before the alignments: a placement is judged first where it stands, on about
  // screen_voxels of the urshape's voxels, with both limits relaxed by screen_relax (support of
  // at least screen_relax x min_support; at most 1 - screen_relax x (1 - max_claimed) claimed)
  // and with what the alignment can still correct allowed for: a voxel is reproduced by free
  // points whose normals are within twice the validation's angle (the alignment turns a
  // placement too), and edges are not judged on their own. Most composed maps land where the urshape is not
  // (another element type, a bare wall, claimed geometry), and the alignments are most of
  // completion's time. 0 = off.
  std::size_t screen_voxels = 128;
  // DetectSymmetries also hands completion twice each of this many of the most common
  // translations between instances, after all the others (CompletionMaps). 0 = off.
  std::size_t doubled_steps = 8;
  double screen_relax = 0.5;  // (0, 1]
  Status Validate() const;
};

// One symmetry of the decomposition, as completion reads it.
struct CompletableSymmetry {
  int id = -1;                                         // its label in point_symmetry
  std::uint32_t base0 = 0;                             // UINT32_MAX: none (lattice search)
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();
  const std::vector<std::uint32_t>* urshape_points = nullptr;   // scan indices (instance 0)
  const std::vector<RigidTransform>* instances = nullptr;       // urshape -> scan, [0] = identity
  const std::vector<std::size_t>* instance_points = nullptr;    // points per instance
};

// Rigid maps t_j * t_i^-1 from each instance i to its `neighbours` nearest others (by where
// each maps `reference`), merged into `relations` when one already moves `centre` to within
// `tolerance` (same handedness, rotation within 2 degrees). Counts how often each was seen.
void RelationsBetweenInstances(const std::vector<RigidTransform>& instances, const Eigen::Vector3d& reference,
                               const Eigen::Vector3d& centre, double tolerance, std::size_t neighbours,
                               std::vector<std::pair<RigidTransform, int>>& relations);

// What became of the placements CompleteInstances tried (each is counted once, at the first
// test it failed).
struct CompletionStats {
  std::size_t tried = 0;        // placements on free scan geometry, not held or tried before
  std::size_t screened_out = 0; // failed the screen before alignment (CompletionOptions::screen_voxels)
  std::size_t unaligned = 0;    // neither B0's lines nor the scan aligned them within a voxel
  std::size_t unsupported = 0;  // the scan did not reproduce the urshape there
  std::size_t too_small = 0;    // reproduced, but claimed fewer than min_instance_fraction points
  std::size_t added = 0;
};

// A proper rigid map whose rotation is within 2 degrees of none: a step.
bool IsTranslation(const RigidTransform& t);

// The maps completion tries, from `relations` (RelationsBetweenInstances' output, most seen
// first): each map, then twice each of the first `doubled_steps` translations (rotation within
// 2 degrees) seen at least 3 times -- a lattice's steps, not the offset between two copies at
// random places -- unless a map already moves `centre` within `tolerance` of where it does. A
// step over an element of another type (the door between two ground-floor windows) is none of
// the maps between neighbouring instances.
std::vector<RigidTransform> CompletionMaps(const std::vector<std::pair<RigidTransform, int>>& relations,
                                           const Eigen::Vector3d& centre, double tolerance, std::size_t doubled_steps);

// What CompleteInstances added to a symmetry.
struct CompletionResult {
  std::vector<RigidTransform> instances;     // the new instances, in order: they continue the symmetry's
  std::vector<std::size_t> instance_points;  // points each new instance claimed
  CompletionStats stats;
};

// Places the symmetry's urshape under each map composed with each instance (and, round by
// round, with the instances added), keeps the placements the scan reproduces and returns them.
// `point_symmetry` / `point_instance` (the decomposition's labels, one per scan point) get the
// points the new instances claim: instance n of the result is labelled
// symmetry.instances->size() + n. `voxel_size` and `max_normal_angle_deg` are the validation's;
// `near` is the distance within which the reference must find a scan point (2 eps_feat in the
// detection). Not thread-safe for the same labels; parallel inside.
StatusOr<CompletionResult> CompleteInstances(const PointCloud& cloud, const KdTree& tree, const LineMatcher& matcher,
                                             const std::vector<RigidTransform>& maps, double voxel_size,
                                             double max_normal_angle_deg, double near, const CompletionOptions& options,
                                             const CompletableSymmetry& symmetry, std::vector<std::int32_t>& point_symmetry,
                                             std::vector<std::int32_t>& point_instance, Progress& progress = NullProgress());

}  // namespace symscan
