// Lattice search: symmetry candidates without bases (beyond the thesis).
//
// A building repeats one grid across its element types. Once symmetries have been found, the
// translations between their neighbouring instances (a facade's bay and floor steps) are known;
// an element type whose scan shows too few feature lines to form bases (ground-floor windows
// seen from a scanner at head height: only their vertical reveals) can still be validated
// under those steps. A candidate is a seed on an unclaimed feature line and the transforms
// k x step (k = +-1, +-2, ... within the scan's extent) for one step; geometric validation
// (with seed screening) decides which of them are instances.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/symmetry/candidate_loop.h"
#include "engine/symmetry/geometric_validation.h"
#include "engine/symmetry/line_features.h"

namespace symscan {

struct LatticeSearchOptions {
  // Searches after the outer loop (DetectSymmetries; search_failed_rounds in a row that find
  // nothing covering min_points end them); 0 = off; >= 0.
  int rounds = 24;
  int seeds = 8;             // unclaimed feature-line samples tried per search; >= 1
  std::size_t steps = 2;     // most common steps tried per seed; >= 1
  int max_multiple = 16;     // largest k in k x step; >= 1
  double min_instance_fraction = 0.25;  // as in the candidate loop; [0, 1)
  // The winner's instances are aligned on the scan (engine/symmetry/align_on_scan.h, this many
  // iterations) and validated again; 0 = off. >= 0.
  int scan_alignment_iterations = 8;
  // DetectSymmetries also keeps, per search, the other candidates that validated on points
  // disjoint from the best's and from each other's (FindLatticeCandidate's `disjoint`), each
  // validated again on the claims then (ValidateLatticeJob) and kept if it still covers
  // min_points.
  bool keep_disjoint = true;
  Status Validate() const;
};

// The best (voxels x instances^2) validated candidate over `seeds` seeds x `steps`, or none.
// `steps` are pure translations. Candidates are validated in parallel; the result does not
// depend on the thread count. With options.keep_disjoint, also the other candidates that
// validated on points disjoint from the best's and from each other's: DetectSymmetries
// validates each again with ValidateLatticeJob once the best is kept (a city block has one
// element type per building that only the lattice search finds).
StatusOr<SearchFind> FindLatticeCandidate(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                          const LineFeatures& features, const std::vector<RigidTransform>& steps,
                                          const ValidationOptions& validation, const LatticeSearchOptions& options,
                                          std::uint64_t seed, Progress& progress = NullProgress());

// One lattice job validated on `claimed` (weak instances dropped), its instances then aligned on
// the scan as FindLatticeCandidate's winner is; none when no second instance or urshape is left.
StatusOr<std::optional<SymmetryCandidate>> ValidateLatticeJob(const ValidationIndex& index,
                                                              const std::vector<std::int32_t>& claimed,
                                                              const LineFeatures& features, const SeededTransforms& job,
                                                              const ValidationOptions& validation,
                                                              const LatticeSearchOptions& options,
                                                              Progress& progress = NullProgress());

}  // namespace symscan
