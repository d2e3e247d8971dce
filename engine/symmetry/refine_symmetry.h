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
  // A new transform is one already known when it moves the reference to within this many
  // eps_feat of a known one's (DetectSymmetries sets it to relation_tolerance_feat); > 0.
  double same_map_feat = 2.0;
  int prediction_rounds = 8;   // prediction passes (each may add instances); >= 0
  std::size_t max_instances = 2000;
  // After revalidation, instances claiming fewer than this fraction of the urshape's points are
  // dropped and the rest validated once more (as in the candidate loop). [0, 1)
  double min_instance_fraction = 0.25;
  // Beyond the thesis: at most this many added transforms per instance already known (the
  // urshape's included) are validated, the best line scores first; 0 = all. On a city-scale scan
  // other designs' windows match some of an urshape's lines, and validated all together such
  // outliers cut the urshape short.
  std::size_t max_added_per_instance = 4;
  Status Validate() const;
};

struct RefinementStats {
  std::size_t added_by_bases = 0;
  std::size_t added_by_prediction = 0;
  std::size_t added_by_lattice = 0;
  std::size_t not_validated = 0;  // additions not validated (RefinementOptions::max_added_per_instance)
};

// For each instance, the index of the instance nearest to it (by where each maps `reference`),
// or the instance itself when there is no other. The step from instance i to its neighbour is
// instances[neighbour[i]] * instances[i].Inverse().
std::vector<std::size_t> NearestInstances(const std::vector<RigidTransform>& instances, const Eigen::Vector3d& reference);

// Of the transforms refinement added (their line scores), the ones validated: all, or with
// per_instance > 0 at most per_instance x `instances` (the instances known before), the best
// scores first and ties in order; indices ascending.
std::vector<std::size_t> AdditionsToValidate(const std::vector<double>& scores, std::size_t instances,
                                             std::size_t per_instance);

// Whether refinement replaces `current` by `extended` (the symmetry validated again with the
// instances refinement added): the thesis' score (voxels x instances^2) must rise and, beyond
// the thesis, the points covered over all instances too. With instances^2 in the score, a
// thousand added instances that shrink the urshape to a voxel would otherwise win.
bool KeepsExtension(const ValidatedSymmetry& current, const ValidatedSymmetry& extended);

// Refines `symmetry` in place. Beyond the thesis, prediction also tries `lattice_steps`:
// translations between neighbouring instances of symmetries found earlier (a facade's bay and
// floor steps). A building repeats its grid across element types: the ground floor's windows,
// whose scan shows too few feature lines for bases, sit one bay step from each other. Each
// prediction needs an unclaimed target and a line score of `inner.min_match_score`. `matcher`
// must be built over `features` (same options as the inner loop).
StatusOr<RefinementStats> RefineSymmetry(const ValidationIndex& index,
                                         const std::vector<std::int32_t>& claimed, const LineFeatures& features,
                                         const LineMatcher& matcher, const std::vector<char>& usable_bases,
                                         const InnerLoopOptions& inner, const ValidationOptions& validation,
                                         const RefinementOptions& options, std::uint64_t seed, SymmetryCandidate& symmetry,
                                         Progress& progress = NullProgress(),
                                         const std::vector<RigidTransform>& lattice_steps = {});

}  // namespace symscan
