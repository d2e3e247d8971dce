// MergeTileDetections: one detection for a whole scan from the detections of its overlapping
// tiles (plan_tiles.h). Three steps:
//  1. Duplicates. Two tiles' instances that share points (an element in the overlap, found
//     by both) are one instance: pairs whose shared points reach `duplicate_overlap` of the
//     smaller are merged, keeping the instance whose points' centroid lies in its own tile's
//     core (else the larger).
//  2. Joins. Two tiles' symmetries are one when one's urshape validates on the other's
//     instances: mapped by each of the other's instance transforms it lands on the scan
//     (within `join_tolerance_res` x eps_res) for `min_join_coverage` of its points on
//     average, and the same holds the other way round. Candidate maps between the two
//     urshape frames come from duplicate instances (T_b^-1 T_a) and, for symmetries that
//     share none (the same window type in tiles far apart), from aligning the urshapes'
//     centroids under each of the `turns` quarter turns about the up axis, refined by ICP.
//     Joined symmetries form one symmetry (union-find), in the frame of the root member, with
//     every member's instances re-expressed in that frame and aligned on the scan (maps chained
//     over several joins drift; align_on_scan.h, needs normals); instances that coincide (same
//     rotation within 2 degrees, urshape centroids within eps_feat) are kept once.
//  3. Labels. Every scan point takes the label its owning tile (whose core holds it) gave,
//     else a label another tile gave it in its overlap; labels of merged duplicates are
//     carried over to the kept instance. A label is kept only where the instance's transform
//     carries the symmetry's urshape onto the point (within label_tolerance_feat x eps_feat:
//     urshape points are sparser where its first placement was scanned from afar).
//     The urshape is the union of the members' urshapes in the frame of the root member (the
//     fullest view among members whose tile core holds it).
// Frames: every position and transform in the scan's local frame (the whole scan's origin,
// which each tile shares). Thread-compatible; runs on the calling thread.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/core/rigid_transform.h"
#include "engine/pipeline/plan_tiles.h"
#include "engine/symmetry/detect_symmetries.h"

namespace symscan {

struct TileSymmetry {
  std::vector<RigidTransform> instances;  // urshape -> scan (local frame)
  PointCloud urshape;                     // urshape points (urshape frame), normals optional
  double score = 0;
  std::size_t urshape_voxels = 0;
  SymmetrySource found_by = SymmetrySource::kOuterLoop;
};

struct TileDetection {
  Tile tile;
  std::vector<std::uint32_t> points;          // whole-scan index of each tile point
  std::vector<std::int32_t> point_symmetry;   // per tile point, -1 = none
  std::vector<std::int32_t> point_instance;   // per tile point, -1 = none
  std::vector<TileSymmetry> symmetries;
};

struct TileMergeOptions {
  double duplicate_overlap = 0.5;   // shared points / smaller instance that makes two one; (0, 1]
  double join_tolerance_res = 3.0;  // landing distance for a join, x eps_res; > 0
  double min_join_coverage = 0.7;   // mean fraction of urshape points that must land; (0, 1]
  int join_samples = 400;           // urshape points tested per direction; >= 10
  int join_instances = 8;           // instances a join is validated on (spread over the list); >= 1
  int turns = 4;                    // quarter turns about z tried for unrelated symmetries; 1 = translation only; [1, 4]
  int icp_iterations = 8;           // refinement of a centroid-aligned candidate; >= 0
  double max_size_ratio = 2.0;      // urshapes whose point counts differ more are never joined; >= 1
  // Every merged placement (and each member's map to the root) is aligned on the scan
  // (align_on_scan.h) with this many iterations and root urshape samples; 0 = off. Needs normals.
  int align_iterations = 4;         // [0, 50]
  int align_samples = 200;          // >= 12
  // A merged label is kept where its placement carries the urshape within this x eps_feat of
  // the point; 0 = every tile label is kept. >= 0
  double label_tolerance_feat = 2.0;
  Status Validate() const;
};

struct TileMergeStats {
  std::size_t tile_symmetries = 0;    // before joining
  std::size_t tile_instances = 0;     // before removing duplicates
  std::size_t duplicates = 0;         // instances merged into another tile's
  std::size_t joins = 0;              // joins accepted (union-find edges)
  std::size_t join_candidates = 0;    // candidate maps validated
  std::size_t coincident = 0;         // instances dropped as the same placement after joining
  std::size_t symmetries = 0;         // after merging
  std::size_t unsupported_labels = 0; // tile labels dropped: the placement does not carry the urshape onto the point
};

struct TileMergeResult {
  SymmetryDetection detection;  // per point of `whole`; urshape_points index `whole`
  TileMergeStats stats;
};

// `whole`: the scan (local frame, normals optional); `tiles`: every tile's detection, their
// `points` indexing `whole`. INVALID_ARGUMENT for inconsistent tiles (label arrays of the
// wrong length, an index past `whole`, a label past the tile's symmetries).
StatusOr<TileMergeResult> MergeTileDetections(const PointCloud& whole, const std::vector<TileDetection>& tiles,
                                              double epsilon_res, double epsilon_feat, const TileMergeOptions& options = {});

}  // namespace symscan
