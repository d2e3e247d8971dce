// RanSaC inner loop of line-feature matching (thesis 4.3.3).
//
// Each trial picks a random base B0 and every base B1..Bn whose descriptor matches (4.3.1).
// For each pair: align the two bases analytically, refine with ICL, grow a region over the
// line graph from B0 (priority queue by distance to B0's corner) keeping segments whose
// point-to-line weight is at least `min_segment_weight` and stopping at `max_growth` of the
// model size, run ICL on the matched segments, grow again, align a last time. Pairs scoring
// below `min_match_score` are dropped; matches that land within `duplicate_distance` of an
// earlier one keep only the better (against "ghosting" on parallel lines). A trial's
// candidate scores mean match score x instances^2 (eq. 4.3); the best trial wins.
//
// Beyond the thesis: trials run in parallel; each trial draws from its own generator seeded
// by (seed, trial index) and ties break by trial index, so any thread count gives the same
// result for the same seed.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/symmetry/line_features.h"

namespace symscan {

struct InnerLoopOptions {
  int trials = 100;                  // thesis 4.3.3: "typically 100"; >= 1
  double icl_sigma_res = 1.0;        // ICL / growth Gaussian sigma in eps_res (thesis 4.7.5); > 0
  double min_segment_weight = 0.02;  // thesis 4.3.3; (0, 1)
  double max_growth = 0.1;           // growth radius as a fraction of the model size (thesis); (0, 1]
  // Beyond the thesis: growth also stops after this many matched segments (the nearest to the
  // base, as growth goes by distance). 10 % of a city block holds hundreds of windows; a match
  // that chains along a whole row would cost time in proportion to the scan for each of the
  // trial's up to max_candidates_per_trial matches (quadratic overall), and a longer chain adds
  // no evidence that the base pair corresponds. >= 3; 0 = no cap.
  std::size_t max_growth_segments = 256;
  // Sum of matched segment weights a base pair needs (thesis 4.3.3 uses 50 at its line density;
  // our line samples are about one per eps_feat, so a 10-segment match is comparable). >= 0.
  double min_match_score = 10;
  double duplicate_distance = 0.5;   // in eps_feat (thesis 4.3.3); > 0
  double descriptor_tolerance = 0.1; // in 1/eps_feat (thesis 4.3.1); > 0
  // Beyond the thesis, exact lines only (LineFeatures::exact): two bases correspond only when
  // their line angles agree within exact_angle_tolerance_deg and the normals of their lines, in
  // the base frame, within exact_normal_tolerance_deg (BaseMatchOptions::normal_tolerance).
  // A mesh's low-polygon curves give tens of thousands of bases, most of them alike under the
  // thesis' descriptor (angle within 8.6 degrees and curvatures); exact copies agree to
  // floating-point precision. Both in (0, 30].
  double exact_angle_tolerance_deg = 1;
  double exact_normal_tolerance_deg = 2;
  int icl_iterations = 10;           // per ICL call in the inner loop; >= 1
  // Beyond the thesis: the ICL passes after each growth align an evenly strided subset of at most
  // this many matched segments (a grown match holds up to max_growth_segments; a rigid transform
  // needs few well-spread line samples, and ICL's cost is iterations x samples x a k-d query).
  // >= 6; 0 = all matched segments.
  std::size_t icl_max_samples = 64;
  // Beyond the thesis: the first ICL (before growth) aligns at most this many of the base's
  // segments, the nearest to its corner (a base on a cornice has hundreds within the growth
  // radius). >= 6; 0 = all.
  std::size_t icl_base_samples = 32;
  std::size_t max_candidates_per_trial = 400;  // cap on B1..Bn (descriptor matches) per trial
  // Beyond the thesis: pre-emptive trials. Each trial first matches B0 against a seeded sample
  // of at most this many of its candidates and estimates eq. 4.3 from the sample (matches
  // scaled to all candidates); only the B0s of the `preempt_keep` best estimates are matched
  // against all their candidates, and the best of those (and of the trials whose sample was
  // all their candidates) wins. A city-scale scan gives a window corner hundreds of candidates,
  // so a round's trials match only the most promising B0s in full. 0 = off (every trial matched
  // in full).
  std::size_t preempt_sample = 32;
  std::size_t preempt_keep = 10;  // >= 1 when preempt_sample is set
  std::uint64_t seed = 1;
  Status Validate() const;
};

struct LineMatch {
  std::uint32_t base = 0;        // Bi
  RigidTransform transform;      // maps B0's neighbourhood onto Bi's
  double score = 0;              // sum of matched segment weights
  std::vector<std::uint32_t> segments;  // B0-side segments that matched
};

struct LineSymmetryCandidate {
  std::uint32_t base0 = 0;
  std::vector<LineMatch> matches;  // excluding the identity
  double mean_score = 0;
  double score = 0;                // mean_score x (matches + 1)^2, eq. 4.3
  int trial = -1;
};

// LineMatcher: the matching machinery of one features set (k-d tree over the line samples, graph
// adjacency), shared by the inner loop, refinement and prediction. Const methods are
// thread-safe.
class LineMatcher {
 public:
  // Keeps references to `features` and `options`, which must outlive the matcher.
  LineMatcher(const LineFeatures& features, const InnerLoopOptions& options);
  ~LineMatcher();
  // Matches one base pair: analytic alignment, ICL, growth, ICL, growth, final ICL.
  LineMatch Match(std::uint32_t base0, std::uint32_t base_i) const;
  // The same from `initial` instead of the analytic alignment (a predicted placement); the
  // returned match's `base` is 0. With `coarse` > 1, a first ICL on B0's base segments with
  // coarse x the ICL sigma (and candidate radius) reaches placements up to about 3 x coarse x
  // sigma off.
  LineMatch Align(std::uint32_t base0, const RigidTransform& initial, double coarse = 1) const;
  // All matches of `base0` against the usable bases with matching descriptors (one trial with
  // a fixed B0); `rng_seed` picks the subset when there are more than the cap.
  LineSymmetryCandidate MatchAll(std::uint32_t base0, const std::vector<std::uint32_t>& usable, std::uint64_t rng_seed) const;
  // MatchAll, computed once per B0 for the matcher's lifetime (the outer loop's rounds draw the
  // same B0 again): the first call fixes the subset (from the options' seed and B0) and the
  // usable bases; later calls return the matches whose Bi is still in `usable_flags` (empty =
  // all), rescored. Thread-safe; the result does not depend on which thread called first.
  LineSymmetryCandidate MatchAllCached(std::uint32_t base0, const std::vector<std::uint32_t>& usable,
                                       const std::vector<char>& usable_flags) const;
  // RunInnerLoop's phase 1: eq. 4.3 estimated from B0's cached sample of preempt_sample
  // candidates; exact when the sample holds all of them or B0 is already matched in full.
  struct Estimate {
    double score = 0;
    bool exact = false;
  };
  Estimate EstimateCached(std::uint32_t base0, const std::vector<std::uint32_t>& usable,
                          const std::vector<char>& usable_flags) const;
  const InnerLoopOptions& options() const;
  const LineFeatures& features() const;
  // Line-matching score of B0's neighbourhood under a given transform (growth only, no ICL).
  double Score(std::uint32_t base0, const RigidTransform& transform) const;
  // Max displacement between two placements of B0's segments.
  double Separation(std::uint32_t base0, const RigidTransform& a, const RigidTransform& b) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Runs all trials and returns the best candidate (no matches when nothing scored).
// `usable_bases` (optional, empty = all) restricts B0 and B1..Bn, e.g. to unvisited bases:
// 0 = neither, 1 = both, 2 = a target B1..Bn only (never drawn as B0).
StatusOr<LineSymmetryCandidate> RunInnerLoop(const LineFeatures& features, const InnerLoopOptions& options,
                                             const std::vector<char>& usable_bases = {},
                                             Progress& progress = NullProgress());
// The same on a matcher whose per-B0 matches (MatchAllCached) outlive the call: the outer loop
// runs 5 inner loops of 100 trials per round, and rounds draw the same B0s again. `seed` draws
// the trials' B0s.
StatusOr<LineSymmetryCandidate> RunInnerLoop(const LineMatcher& matcher, std::uint64_t seed,
                                             const std::vector<char>& usable_bases = {},
                                             Progress& progress = NullProgress());

}  // namespace symscan
