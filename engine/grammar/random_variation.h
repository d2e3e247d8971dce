// RandomVariation: a random product of a shape grammar (thesis 5.3, random variations): docking
// sites are drawn at random and each drawn site's shape operation is kept when it is independent
// of the ones kept so far (OperationFootprint: neither removes nor covers what another copies,
// and their copies do not collide); a draw that is not independent is a failed rule. After
// `max_failures` failed draws in a row the remaining sites keep their exemplar geometry (the
// thesis' fall-back), and at most `max_operations` operations are applied. The kept operations
// are then applied at once (ApplyShapeOperations).
//
// Every operation of a grammar site is r-similar on its own (its site band is r-symmetric under
// its T) and independent operations touch disjoint regions, so the product is r-similar to the
// exemplar wherever the sites were cut cleanly (CheckRSimilarity verifies it).
//
// Deterministic for a given seed. Pure function; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"
#include "engine/grammar/apply_shape_operation.h"
#include "engine/grammar/extract_grammar.h"
#include "engine/grammar/mesh_voxel_geometry.h"

namespace symscan {

struct VariationOptions {
  std::uint64_t seed = 1;
  std::size_t max_operations = 8;  // bound on the operations of one variant; >= 1
  int max_failures = 10;           // failed draws in a row before the rest keep their geometry (thesis: 10); >= 1
  Status Validate() const;
};

struct Variation {
  TriangleMesh mesh;
  std::vector<int> sites;          // the docking sites whose operations were applied, in draw order
  std::size_t failed_draws = 0;    // draws dropped as not independent of the kept ones
};

// `grammar` was extracted on `geometry`, built from `mesh`. A grammar without docking sites
// gives the exemplar unchanged. INVALID_ARGUMENT for bad options; CANCELLED when stopped.
StatusOr<Variation> RandomVariation(const TriangleMesh& mesh, const MeshVoxelGeometry& geometry,
                                    const ShapeGrammar& grammar, const VariationOptions& options,
                                    Progress& progress = NullProgress());

}  // namespace symscan
