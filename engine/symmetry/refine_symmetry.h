// RefineSymmetry (thesis 4.5.2): more instances for a validated symmetry.
//  1. Adjacent bases: bases covered by an instance vote, in urshape coordinates, for the
//     urshape bases they correspond to; up to `sampled_bases` are drawn with probability
//     proportional to their votes and matched again; matches landing outside the known
//     instances become new instances.
//  2. Prediction: the relative transform between neighbouring instances is applied once more
//     at the boundary of what was found; where the urshape's lines match there, a new instance.
// The symmetry is then validated again with all instances.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/symmetry/candidate_loop.h"

namespace symscan {

struct RefinementOptions {
  int sampled_bases = 5;       // thesis 4.5.2: "typically 5"; >= 0
  int prediction_rounds = 8;   // prediction passes (each may add instances); >= 0
  std::size_t max_instances = 2000;
  Status Validate() const;
};

struct RefinementStats {
  std::size_t added_by_bases = 0;
  std::size_t added_by_prediction = 0;
};

// Refines `symmetry` in place. `matcher` must be built over `features` (same options as the
// inner loop).
StatusOr<RefinementStats> RefineSymmetry(const ValidationIndex& index,
                                         const std::vector<std::int32_t>& claimed, const LineFeatures& features,
                                         const LineMatcher& matcher, const std::vector<char>& usable_bases,
                                         const InnerLoopOptions& inner, const ValidationOptions& validation,
                                         const RefinementOptions& options, std::uint64_t seed, SymmetryCandidate& symmetry,
                                         Progress& progress = NullProgress());

}  // namespace symscan
