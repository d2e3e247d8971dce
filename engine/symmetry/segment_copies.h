// Segment copies (beyond the thesis): whole elements that recur as separate pieces of
// geometry, found by matching the scan's segments directly instead of growing from line bases.
//
// With the support planes taken out (engine/symmetry/support_planes.h), the free points of the
// scan fall apart into segments: cells (PointCells, cell_res x eps_res) that hold such points
// are linked to every such cell within `link_cells` steps, and each connected set is a
// segment. Every segment of at least `min_segment_points` points (at most max_segments,
// largest first) is compared with the representatives of the groups found so far, largest
// first, and joins the group it matches best; one that matches none starts a group.
//
// A comparison aligns the representative R onto the segment S (reflections included): the
// rotations that carry R's principal axes onto S's, each also spun in `spin_steps` steps about
// each axis (a letter turned in the plate's plane, a chair turned on the floor), with the
// centroids on each other, are ranked by the mean distance of a few R samples to S (capped);
// the best `refine_candidates` are refined by point-to-plane alignment on S (AlignOnScan:
// coarse, then within 3 x tolerance). S matches R when, under the refined map, at least
// `min_cover` of R's samples land within the tolerance (tolerance_res x eps_res + tolerance_noise
// x noise)
// of S's points and of S's samples on R's (both ways: one of two letters that share strokes
// covers the other only in part), and the better of the two is at least `min_best_cover`
// (occlusion differs between copies, so one way may see less).
//
// Grouping takes two passes. In the first, a segment joins a group only when both covers reach
// `strict_cover`: two element types that share most of their shape (glyphs that differ by a
// notch cover each other 0.7-0.8 both ways) then start groups of their own. In the second,
// each segment still alone joins the group it matches best at `min_cover` (a copy the scanner
// saw from another side).
//
// The result is what DetectSymmetries' segment stage keeps: a group of two or more segments is
// a symmetry whose urshape is its representative and whose instances are the other segments
// under their maps.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/symmetry/concave_split.h"
#include "engine/symmetry/support_planes.h"

namespace symscan {

struct SegmentCopiesOptions {
  bool enabled = true;
  SupportPlaneOptions support = {};
  int link_cells = 2;                     // [1, 4]
  std::size_t min_segment_points = 100;   // >= 10
  // A group is kept as a symmetry when its segments hold this many points together (every
  // segment was matched whole, both ways, so the detection's min_points is not needed here).
  std::size_t min_group_points = 1000;    // >= 1
  std::size_t max_segments = 2000;        // >= 2
  double max_size_ratio = 2.0;            // segments compared only when cells and extents differ less; > 1
  int spin_steps = 12;                    // [1, 72]
  int refine_candidates = 3;              // [1, 16]
  double tolerance_res = 2.0;             // > 0
  double tolerance_noise = 1.0;           // times the noise estimate, added to the tolerance; >= 0
  double min_cover = 0.6;                 // (0, 1]
  double strict_cover = 0.85;             // the first pass's min_cover; (0, 1]
  double min_best_cover = 0.8;            // (0, 1]
  // Whether completion (CompletionOptions) also places these symmetries' urshapes under the
  // instance maps. Every segment was compared already, so completion can only add a copy that
  // the segmentation merged with its neighbour, or a place where the urshape's map lands on
  // geometry that differs from it.
  bool complete = false;
  // Meshes (a `parts` label per point): every connected piece of the mesh is a segment of its
  // own, so parts that only touch (a wheel on its axle, a window in its wall) are compared on
  // their own, and a planar piece is not taken out as support (a roof panel). A piece whose
  // points off the support planes fall apart into two or more segments of min_segment_points
  // is an assembly (a plate with its glyphs, modelled as one piece) and gives those instead.
  // Pieces below min_segment_points are left to the outer loop.
  // The pieces of kept groups are never support.
  bool split_mesh_parts = true;
  // A segment that matched no other whole is cut at its concave creases
  // (SplitAtConcaveCreases, concave_split.h), and the parts of all such segments (at least
  // min_segment_points each; a segment that leaves fewer than two stays whole) are grouped
  // again the same way: copies that touch each other or their body (touching teapots, a
  // truck's wheels, a molecule's atoms) pair part by part.
  bool split_concave = true;
  ConcaveSplitOptions concave = {};
  Status Validate() const;
};

struct SegmentCopy {
  std::vector<std::uint32_t> points;      // the segment's scan points, ascending
  RigidTransform transform;               // representative -> this segment
  double cover_forward = 0;               // share of the representative's samples landing on it
  double cover_backward = 0;              // share of its samples landing on the representative
};

// Groups of whole segments come first, then groups of concave parts.
struct SegmentCopyGroup {
  std::vector<std::uint32_t> urshape_points;  // the representative's scan points, ascending
  std::vector<SegmentCopy> copies;            // the other segments (at least one)
};

struct SegmentCopiesStats {
  std::size_t support_planes = 0, support_points = 0, planar_regions = 0;
  std::size_t segments = 0;       // of at least min_segment_points
  std::size_t comparisons = 0;    // representative-segment pairs aligned
  std::size_t matched = 0;        // segments that joined a group
  std::size_t split_segments = 0; // segments that matched nothing whole and were cut at concave creases
  std::size_t concave_parts = 0;  // the parts they gave (of at least min_segment_points)
};

struct SegmentCopies {
  std::vector<SegmentCopyGroup> groups;  // largest representative first
  std::vector<char> on_support;          // per scan point: 1 = on a support plane (SupportPlanes)
  SegmentCopiesStats stats;
};

// Segments of the points free in `claimed` (per scan point; -1 = free; may be empty) and their
// groups of copies. `parts` (per scan point, the mesh piece it lies on, -1 = none; empty for
// scans) splits segments where pieces meet. `cloud` needs normals. INVALID_ARGUMENT for bad
// options, epsilon_res <= 0 or a `claimed` or `parts` of the wrong size, FAILED_PRECONDITION without normals, CANCELLED when
// `progress` is stopped. Parallel inside; the result does not depend on the thread count.
StatusOr<SegmentCopies> FindSegmentCopies(const PointCloud& cloud, const std::vector<std::int32_t>& claimed,
                                          std::span<const std::int32_t> parts, double epsilon_res, double noise, const SegmentCopiesOptions& options,
                                          Progress& progress = NullProgress());

}  // namespace symscan
