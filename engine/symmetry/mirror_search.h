// Mirror search: self-symmetric elements without a partner (beyond the thesis).
//
// A door is unique on its facade, but mirror-symmetric about its own axis, and that axis is one
// of the mirror planes the facade's verified relations already hold (the bays are mirror images
// of each other about the same planes). After the outer loop and the lattice search, the
// geometry no symmetry explains is tried under those mirrors: a candidate is a seed on an
// unclaimed feature line and one verified reflection that maps it onto unclaimed scan geometry;
// geometric validation grows the urshape (the element's one half) and its mirror image (the
// other half), which meet at the plane. The best candidate (voxels x instances^2) is returned.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"
#include "engine/symmetry/candidate_loop.h"
#include "engine/symmetry/geometric_validation.h"
#include "engine/symmetry/line_features.h"

namespace symscan {

struct MirrorSearchOptions {
  // At most this many searches after the lattice search (DetectSymmetries keeps each result that
  // covers its min_points, and stops after its search_failed_rounds in a row that do not; a city
  // block has a door per building); 0 = off; >= 0.
  int rounds = 8;
  // DetectSymmetries also keeps, per search, the other candidates that validated on points
  // disjoint from the best's and from each other's (FindMirrorCandidate's `disjoint`), each
  // validated again on the claims then and kept if it still covers min_points: one search of
  // 24 candidates finds the doors of several buildings.
  bool keep_disjoint = true;
  // Seed x mirror candidates validated per search: unclaimed feature-line samples, in a seeded
  // shuffle, each with the mirrors (mirrors_per_seed) whose image of it lands on unclaimed scan
  // geometry; >= 1.
  int candidates = 24;
  // Per seed, at most this many mirrors: the planes nearest the seed (an element's own axis
  // runs through it; a city block verifies hundreds of planes between buildings, which would
  // fill `candidates` from one or two seeds). 0 = every mirror; >= 0.
  int mirrors_per_seed = 2;
  // Relations (reflections) verified with at least this support are the mirrors; [0, 1].
  double min_support = 0.5;
  // A find under the mirror of a kept 2-instance reflection that covers less than this fraction
  // of that symmetry's points, and of whose points at least merge_min_contact lie within a
  // validation voxel of that symmetry's, is a piece of the same mirror image its growth did not
  // reach (a strip of window edges under a building's own mirror): DetectSymmetries adds its
  // points to that symmetry's two instances (by side of the plane) instead of keeping a
  // symmetry of its own. Finds elsewhere under the same plane (a facade's elements mirrored
  // about its middle) stay symmetries of their own. [0, 1); 0 = off.
  double merge_fraction = 0.25;
  double merge_min_contact = 0.1;  // [0, 1]
  Status Validate() const;
};

// The reflections among `relations` (scan -> scan transforms, with their support) that
// FindMirrorCandidate tries: support >= options.min_support, in the order given.
std::vector<RigidTransform> VerifiedMirrors(const std::vector<std::pair<RigidTransform, double>>& relations,
                                            const MirrorSearchOptions& options);

// The candidates FindMirrorCandidate validates: unclaimed feature-line samples in a shuffle
// seeded by `seed`, each (as the job's reference) with at most options.mirrors_per_seed of
// `mirrors`, nearest planes first, that move it by more than two validation voxels onto
// unclaimed scan geometry within a voxel; at most options.candidates jobs of one mirror each.
StatusOr<std::vector<SeededTransforms>> MirrorCandidates(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                                         const LineFeatures& features, const std::vector<RigidTransform>& mirrors,
                                                         const ValidationOptions& validation, const MirrorSearchOptions& options,
                                                         std::uint64_t seed);

// The best (voxels x instances^2, ties to the earliest candidate) validated candidate, or none.
// With options.keep_disjoint, also the other candidates that validated on points disjoint from
// the best's and from each other's (greedily, best first): a city block's doors, found in one
// search. They were validated without the best's claims; the caller validates them again
// before keeping. Candidates are validated in parallel; the result does not depend on the
// thread count.
StatusOr<SearchFind> FindMirrorCandidate(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                         const LineFeatures& features, const std::vector<RigidTransform>& mirrors,
                                         const ValidationOptions& validation, const MirrorSearchOptions& options,
                                         std::uint64_t seed, Progress& progress = NullProgress());

}  // namespace symscan
