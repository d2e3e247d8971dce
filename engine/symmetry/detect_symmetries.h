// DetectSymmetries: the outer loop of partial symmetry detection (thesis 4.5).
//
// Each round runs the candidate loop on what is still unclaimed, refines the winner
// (adjacent bases, prediction) and records it when it covers at least `min_points` points;
// its points are then claimed and the bases on them marked visited. Symmetries come out in
// order of importance. Beyond the thesis, every instance transform that validation verified
// in any candidate, including ones whose geometry a stronger symmetry had already claimed, is
// kept in `relations` (e.g. the global reflection of a facade whose windows were claimed first).
#pragma once

#include <cstdint>
#include <vector>

#include "engine/symmetry/candidate_loop.h"
#include "engine/symmetry/close_instance_gaps.h"
#include "engine/symmetry/lattice_search.h"
#include "engine/symmetry/mirror_search.h"
#include "engine/symmetry/complete_instances.h"
#include "engine/symmetry/refine_symmetry.h"
#include "engine/symmetry/segment_copies.h"
#include "engine/symmetry/verify_instances.h"

namespace symscan {

struct SymmetryDetectionOptions {
  // First, beyond the thesis: whole elements that recur as separate segments once the support
  // planes are taken out (engine/symmetry/segment_copies.h); the outer loop then works on the
  // rest.
  SegmentCopiesOptions segments = {};
  InnerLoopOptions inner = {};
  ValidationOptions validation = {};
  CandidateLoopOptions candidates = {};
  RefinementOptions refinement = {};
  LatticeSearchOptions lattice = {};  // after the outer loop (engine/symmetry/lattice_search.h)
  MirrorSearchOptions mirror = {};    // after the lattice search (engine/symmetry/mirror_search.h)
  CompletionOptions completion = {};  // after the searches (engine/symmetry/complete_instances.h)
  InstanceVerificationOptions verification = {};  // after completion (engine/symmetry/verify_instances.h)
  GapClosingOptions gap_closing = {};  // last (engine/symmetry/close_instance_gaps.h)
  // Outer rounds; >= 1. A safety cap that keeps a city-scale scan's loop bounded: the loop
  // ends on its own after max_failed_rounds rounds in a row find nothing covering min_points,
  // and the cap lies above the rounds a city-scale scan needs, since a loop cut short leaves
  // elements unexplained (thesis 4.5).
  int max_outer = 200;
  std::size_t min_points = 1000;   // thesis 4.5.1; a symmetry must cover this many points; >= 1
  // The outer loop stops after this many rounds in a row whose best candidate covers fewer
  // than min_points (thesis 4.5 stops after the first, so one unlucky RanSaC round would end
  // the search with whole regions unexplained). With the round's disjoint runners-up kept
  // (CandidateLoopOptions::keep_disjoint) what is left is harder to match, so several failed
  // rounds in a row are allowed. >= 1.
  int max_failed_rounds = 8;
  // The same for the lattice and mirror searches (their rounds in a row that keep nothing). >= 1.
  int search_failed_rounds = 5;
  // Beyond the thesis, speed only: validation's plane fits find their free points in k-d trees
  // of the points still free (ValidationIndex::free_tree), rebuilt as symmetries claim points.
  // The same fits either way; false = every fit searches the whole scan (the bench's baseline).
  bool free_point_trees = true;
  // Beyond the thesis: a symmetry with only two instances that covers more than this fraction
  // of the scan (the global reflection of a facade found before its windows) is kept as a
  // relation only, and the search goes on, so the decomposition keeps the recurring elements
  // (issue: "keep the decomposition as the main output"). When the search ends, each such
  // symmetry is validated again on what is still unclaimed and kept if it covers min_points
  // (a building with no recurring element below its reflection still gets its two halves).
  // 1 = off. (0, 1].
  double max_global_fraction = 0.5;
  // Beyond the thesis: a symmetry whose instances sit on a lattice (two pairs of them related by
  // the same translation: a facade's windows) is completed (CompletionOptions) as soon as it is
  // kept, with the maps between instances known by then, before later rounds claim pieces of the
  // elements it would reach: a ground-floor window symmetry found with 3 of its 5 windows gets
  // the other 2 under the window symmetry's bay step before a fragment claims their sides.
  // Completion still runs for every symmetry at the end. Copies at random places (a glyph
  // plate) have no lattice and wait for the end: completed early, a piece that recurs inside
  // its own copies claims the rest of them before their own symmetry is found.
  bool early_completion = true;
  // Two transforms are one relation (and one map for completion, prediction and the lattice
  // steps) when they move the scan's centre to within this many eps_feat of each other and
  // their rotations differ by at most same_rotation_deg. (0, 100]; (0, 45].
  double relation_tolerance_feat = 2.0;
  double same_rotation_deg = 2.0;
  std::uint64_t seed = 1;
  Status Validate() const;
};

// The stage that found a symmetry (result.json "found_by").
enum class SymmetrySource {
  kSegmentCopies,     // segment stage: a group of matching segments (engine/symmetry/segment_copies.h)
  kOuterLoop,         // won an outer-loop round (thesis 4.5)
  kOuterRunnerUp,     // a round's candidate disjoint from the winner (CandidateLoopOptions::keep_disjoint)
  kLattice,           // lattice search, best of its round
  kLatticeRunnerUp,   // lattice search, a disjoint runner-up (LatticeSearchOptions::keep_disjoint)
  kMirror,            // mirror search (or one of its disjoint runners-up)
  kDeferredGlobal,    // a deferred 2-instance global symmetry, on what the decomposition left
};
const char* SymmetrySourceName(SymmetrySource s);  // "outer_loop", "outer_runner_up", ...

struct DetectedSymmetry {
  SymmetrySource found_by = SymmetrySource::kOuterLoop;
  std::uint32_t base0 = 0;
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();
  std::vector<RigidTransform> instances;      // urshape -> scan, [0] = identity
  std::vector<std::size_t> instance_points;
  std::vector<std::uint32_t> urshape_points;  // scan indices (urshape frame = instance 0 = scan frame)
  std::size_t urshape_voxels = 0;
  std::size_t filled_voxels = 0;              // of which enclosed flat regions (ValidationOptions::fill_max_ratio)
  double score = 0;
  double line_score = 0;                      // eq. 4.3 of the winning line candidate
  RefinementStats refinement;
  std::size_t added_by_completion = 0;        // instances CompleteInstances added
  std::size_t merged_mirror_finds = 0;        // mirror-search finds joined to it (MirrorSearchOptions::merge_fraction)
};

struct SymmetryRelation {
  RigidTransform transform;  // scan -> scan
  double support = 0;        // fraction of the urshape's points the image covered, in [0, 1]
  int symmetry = -1;         // the first symmetry found that it became part of, or -1
};

// How far the search got, summed over the outer rounds: an empty result is explained from it
// (NothingFoundReason, engine/pipeline/nothing_found.h).
struct DetectionFunnel {
  std::size_t bases = 0;              // bases the search started with
  std::size_t line_candidates = 0;    // candidates the inner loops matched from them
  std::size_t validations = 0;        // distinct candidates validated
  std::size_t grew = 0;               // of which grew an urshape with a second instance
  std::size_t evidence_rejected = 0;  // of which lost every instance to the feature-evidence rule
  std::size_t below_min_points = 0;   // rounds whose best symmetry covered fewer than min_points
  std::size_t largest_cover = 0;      // most points a round's best symmetry covered
  std::size_t deferred_global = 0;    // 2-instance symmetries over max_global_fraction (relations only)
  std::size_t segments = 0;           // segment stage: segments compared (SegmentCopiesStats)
  std::size_t segment_comparisons = 0;
  std::size_t segments_cut = 0;       // segments matching nothing whole, cut at concave creases
  std::size_t concave_parts = 0;      // the parts they gave
  std::size_t segment_groups = 0;     // groups of copies kept as symmetries
  std::size_t unverified_instances = 0;   // dropped by instance verification (InstanceVerificationOptions)
  std::size_t unverified_symmetries = 0;  // of which the symmetries left with one instance
  std::size_t snapped_reflections = 0;    // instances given a global mirror plane's map (ReflectionSnapOptions)
};

struct SymmetryDetection {
  std::vector<DetectedSymmetry> symmetries;  // most important first
  std::vector<std::int32_t> point_symmetry;  // per scan point, or -1
  std::vector<std::int32_t> point_instance;  // per scan point, or -1
  std::vector<SymmetryRelation> relations;
  int outer_rounds = 0;
  // Wall-clock seconds over all rounds: inner loops, candidate validation (with pruning),
  // refinement (with its validation).
  double inner_loop_s = 0, validation_s = 0, refinement_s = 0;
  double segments_s = 0;    // the segment stage
  double completion_s = 0;  // CompleteInstances over all symmetries
  double gap_closing_s = 0;  // CloseInstanceGaps
  GapClosingStats gap_closing;
  DetectionFunnel funnel;
};

// Runs the stages in order (engine/symmetry/detection_state.h): the outer loop, the lattice and
// mirror searches, deferred global symmetries, completion, gap closing, the final order.
// `tree` is over cloud.positions and `features` were extracted from `cloud`. INVALID_ARGUMENT
// for bad options, CANCELLED when `progress` is stopped. Parallel inside; the same options
// (seed included) give the same result for any thread count.
StatusOr<SymmetryDetection> DetectSymmetries(const PointCloud& cloud, const KdTree& tree, const LineFeatures& features,
                                             const SymmetryDetectionOptions& options, Progress& progress = NullProgress());

}  // namespace symscan
