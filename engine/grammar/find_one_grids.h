// FindOneGrids: the 1-grids of a shape grammar (thesis 5.1.4, "regular grids").
//
// Insert and delete operations of one transformation T are dual: each undoes the other, and an
// insert can be repeated, since the inserted piece holds a docking site for the next. A
// transformation with both an insert and a delete docking site is a 1-grid with generator T.
// Its count is the number of copies of the repeated element in the exemplar: the element is
// the delete operation's secondary docker where it is r-symmetric under T (the first copy,
// without the model's border), and the count is 1 + the largest k for which T^k carries at
// least `feature_fraction` of the element's informative feature voxels onto matching geometry
// (voxels with a feature line that T does not slide along itself: for a translation, a line
// not parallel to it). A grid and the grid of its inverse are one; the one kept is the first.
// Grids that repeat a simpler one are dropped: a generator that is a power T^k of a simpler
// grid's generator (k up to that grid's count), possibly followed by a candidate symmetric on
// 90 % of the model (a glide reflection along a mirror-symmetric row is the translation
// followed by the mirror), or one whose first copy and count are the same. Simpler: proper motions before
// reflections, then smaller turns, then shorter moves. Ids are assigned in that order.
#pragma once

#include <cstddef>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/grammar/elementary_docking_sites.h"
#include "engine/grammar/r_symmetry.h"

namespace symscan {

struct OneGridOptions {
  double feature_fraction = 0.5;  // share of the element's informative feature voxels T^k must keep; (0, 1]
  int max_count = 1000;           // copies counted at most; >= 2
  Status Validate() const;
};

struct GrammarGrid {
  int id = 0;
  int k = 1;                      // degrees of freedom
  std::vector<int> generators;    // indices of transformations
  std::vector<int> counts;        // copies in the exemplar, per generator
  int insert_site = -1;           // the grid's insert and delete docking sites (grammar site ids)
  int delete_site = -1;
};

// One transformation's operations, as the grammar keeps them.
struct TransformationOperations {
  int transformation = 0;         // index into the transformations
  int inverse = -1;               // index of its inverse
  std::vector<int> insert_sites;  // grammar site ids of its insert operations
  std::vector<int> delete_sites;
  // The delete operations' secondary dockers, per entry of delete_sites.
  std::vector<std::vector<std::uint32_t>> delete_secondary_dockers;
};

// `solver` computes the symmetries on the grammar's geometry; `forward[t]` is xi_r of
// transformation t. CANCELLED when stopped.
StatusOr<std::vector<GrammarGrid>> FindOneGrids(const RSymmetrySolver& solver,
                                                const std::vector<RigidTransform>& transformations,
                                                const std::vector<const RSymmetry*>& forward,
                                                const std::vector<TransformationOperations>& operations,
                                                const OneGridOptions& options, Progress& progress = NullProgress());

}  // namespace symscan
