// RunCandidateLoop (thesis 4.5.1): several inner-loop results, each validated on the full
// geometry; the best by voxel-quantised urshape size x instances^2 wins.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/spatial/kd_tree.h"
#include "engine/symmetry/geometric_validation.h"
#include "engine/symmetry/ransac_inner_loop.h"

namespace symscan {

struct CandidateLoopOptions {
  int candidates = 5;  // thesis 4.5.1; >= 1
  // Instances that claim fewer points than this fraction of the urshape's are dropped and the
  // rest validated again. [0, 1).
  double min_instance_fraction = 0.25;
  // Beyond the thesis: instances that disagreed at more than this fraction of the voxels where
  // growth stopped on a mismatch are dropped and the rest validated again; the result is kept
  // when the urshape grows by `min_growth_gain` (the dropped instances stay free for a later
  // round: the balcony windows become their own symmetry instead of cutting every window's
  // urshape at the sill). [0, 1]; 1 = off.
  double max_block_fraction = 0.3;
  double min_growth_gain = 1.25;  // >= 1
  // Beyond the thesis: a candidate whose instances together cover fewer points than this only
  // wins the round when no candidate covers that many. The thesis' score (urshape voxels x
  // instances^2) otherwise lets a one-voxel urshape repeated on every window corner of a
  // city-scale scan beat every window, and the round is lost (the detection drops symmetries
  // below its min_points after refinement). DetectSymmetries sets it to its min_points. 0 = off.
  std::size_t min_points = 0;
  // Beyond the thesis: the round also returns the validated candidates whose points are
  // disjoint from the winner's and from each other's (CandidateLoopResult::disjoint), and
  // DetectSymmetries validates each again on the claims once the winner is kept, refines it and
  // keeps it as well when it still covers min_points. The thesis keeps one symmetry per round;
  // a city block's candidates are often windows of different buildings, each a symmetry a later
  // round would find again at the cost of a full round.
  bool keep_disjoint = true;
  // ... when its score (urshape voxels x instances^2, after refinement) is at least this
  // fraction of the winner's: a much weaker candidate (a pair of small parts beside a facade's
  // windows) is left for a later round, where a larger symmetry over the same geometry may win
  // it. [0, 1].
  double disjoint_min_score_fraction = 0.25;
  Status Validate() const;
};

// One validated symmetry with the line matching it came from.
struct SymmetryCandidate {
  LineSymmetryCandidate lines;
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();  // urshape growth seed (B0's corner)
  ValidatedSymmetry validated;
};

// The candidate loop's order (thesis 4.5.1, with CandidateLoopOptions::min_points): whether `a`
// wins over `b`. A candidate covering min_points beats one that does not; otherwise the higher
// score (urshape voxels x instances^2) wins, and a tie keeps `b` (the earlier candidate).
bool RanksAbove(const ValidatedSymmetry& a, const ValidatedSymmetry& b, std::size_t min_points);

// ValidateSymmetry, then once more without the instances that claim fewer than `fraction` of
// the urshape's points (when any do and some remain).
StatusOr<ValidatedSymmetry> ValidateDroppingWeakInstances(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                                          const Eigen::Vector3d& reference, const std::vector<RigidTransform>& transforms,
                                                          double epsilon_res, const ValidationOptions& validation, double fraction,
                                                          Progress& progress);

// Candidates without a base (lattice search, mirror search): a growth seed and its transforms.
struct SeededTransforms {
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();
  std::vector<RigidTransform> transforms;
};

// One validated job of ValidateBestSeeded's `runners_up`.
struct SeededResult {
  std::size_t job = 0;                // index into the jobs
  double score = 0;                   // ValidatedSymmetry::score
  std::vector<std::uint32_t> points;  // scan points its instances claimed, ascending
};

// ValidateBestSeeded's result.
struct SeededValidation {
  std::optional<SymmetryCandidate> best;  // none when no job validated
  // With keep_runners_up: the other jobs that validated, best first (score, then job order),
  // each with the scan points its instances claimed (ascending).
  std::vector<SeededResult> runners_up;
};

// Each job through ValidateDroppingWeakInstances, in parallel; the best (highest score, ties to
// the earliest job) with a second instance and an urshape, or none. Only the best is kept as
// validations finish (ties go to the earliest job), so any schedule picks the same one.
// The result has no base (lines.base0 = UINT32_MAX).
StatusOr<SeededValidation> ValidateBestSeeded(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                              const std::vector<SeededTransforms>& jobs, double epsilon_res,
                                              const ValidationOptions& validation, double fraction, Progress& progress,
                                              bool keep_runners_up = false);

// What the lattice and mirror searches find in one search.
struct SearchFind {
  std::optional<SymmetryCandidate> best;  // none when nothing validated
  // With the search's keep_disjoint: the other candidates that validated on points disjoint
  // from the best's and from each other's (DisjointRunnersUp), to be validated again on the
  // claims once the best is kept.
  std::vector<SeededTransforms> disjoint;
};

// The jobs of `runners_up` (best first) whose points are disjoint from `best`'s and from those
// of every job taken before them: the lattice and mirror searches validate these again on the
// claims once `best` is kept (one search of many seeds finds the elements of several buildings).
std::vector<SeededTransforms> DisjointRunnersUp(const ValidatedSymmetry& best, const std::vector<SeededResult>& runners_up,
                                                const std::vector<SeededTransforms>& jobs);

// Indices of the candidates of `all` other than all[best] that cover min_points and whose points
// are disjoint from all[best]'s and from those of every index returned before them, in the
// candidate loop's order (RanksAbove; ties keep the earlier index). Empty when best is out of
// range.
std::vector<std::size_t> DisjointCandidates(const std::vector<SymmetryCandidate>& all, std::size_t best,
                                            std::size_t min_points);

// Validates the line candidate: transforms landing on the same place are reduced to the best
// scoring one, weak instances are pruned (one revalidation).
StatusOr<SymmetryCandidate> ValidateLineCandidate(const ValidationIndex& index,
                                                  const std::vector<std::int32_t>& claimed, const LineFeatures& features,
                                                  const LineSymmetryCandidate& lines, const ValidationOptions& validation,
                                                  const CandidateLoopOptions& options, Progress& progress);

// Drops the instances that blocked the candidate's growth (CandidateLoopOptions::
// max_block_fraction) and validates the rest again; keeps that when the urshape grows by
// min_growth_gain. The candidate loop applies it to each round's winner.
Status PruneBlockingInstances(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                              const LineFeatures& features, const ValidationOptions& validation,
                              const CandidateLoopOptions& options, SymmetryCandidate& candidate,
                              Progress& progress = NullProgress());

struct CandidateLoopResult {
  std::optional<SymmetryCandidate> best;
  std::vector<SymmetryCandidate> all;  // every validated candidate (for the relations list)
  // With CandidateLoopOptions::keep_disjoint: indices into `all` of the candidates covering
  // min_points whose points (as validated this round) are disjoint from the best's and from
  // those of every candidate listed before them, best-ranked first.
  std::vector<std::size_t> disjoint;
  // B0 of each candidate whose validation grew nothing (no urshape voxel, no second instance):
  // growth from that base fails the same way next round, so the outer loop visits it.
  std::vector<std::uint32_t> failed_bases;
  // Their matched bases B1..Bn: a failed candidate's B0 stands for a pattern whose copies are
  // these bases, and drawing one of them as B0 next round fails the same way, so the outer loop
  // keeps them as targets but draws no B0 among them (usable flag 2).
  std::vector<std::uint32_t> failed_targets;
  // Distinct line candidates validated: the inner loops often return one candidate several
  // times, and its copies share one validation.
  std::size_t validations = 0;
  // Line candidates with matches the inner loops returned, and of the validated ones those whose
  // instances all fell to the feature-evidence rule (ValidationOptions::min_feature_voxels).
  std::size_t line_candidates = 0, evidence_rejected = 0;
  double inner_loop_s = 0, validation_s = 0;  // wall-clock seconds of this round's two stages
};

StatusOr<CandidateLoopResult> RunCandidateLoop(const ValidationIndex& index,
                                               const std::vector<std::int32_t>& claimed, const LineFeatures& features,
                                               const std::vector<char>& usable_bases, const InnerLoopOptions& inner,
                                               const ValidationOptions& validation, const CandidateLoopOptions& options,
                                               std::uint64_t seed, Progress& progress = NullProgress());
// The same on a matcher shared by every round (its per-B0 matches are reused; the inner-loop
// options are the matcher's).
StatusOr<CandidateLoopResult> RunCandidateLoop(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                               const LineMatcher& matcher, const std::vector<char>& usable_bases,
                                               const ValidationOptions& validation, const CandidateLoopOptions& options,
                                               std::uint64_t seed, Progress& progress = NullProgress());

}  // namespace symscan
