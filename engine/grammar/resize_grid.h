// ResizeOneGrid: a 1-grid of a shape grammar resized to a given count (thesis 5.1.4, "regular
// grids": the dual insert and delete operations of its generator T add or remove one element).
// Each step rebuilds the voxel geometry of the current shape, finds the elementary operations of
// T there (ExtractGrammar with T as the only candidate), and applies the insert (growing) or
// the delete (shrinking) whose transformation is T; so every step is one r-similar operation
// on the shape the previous step made, and the count changes by one per step.
//
// Frames: the mesh's own. Deterministic. Parallel inside (the r-symmetries).
#pragma once

#include "engine/core/progress.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"
#include "engine/grammar/extract_grammar.h"

namespace symscan {

struct GridResizeOptions {
  GrammarOptions grammar = {};  // grammar.symmetry.r must be set (> 0)
  double voxel_size = 0;        // eps_s of the grammar (r / 4); > 0
  int max_steps = 256;          // |wanted - count| beyond this: INVALID_ARGUMENT; >= 1
  Status Validate() const;
};

struct GridResize {
  TriangleMesh mesh;
  int steps = 0;                // operations applied (|wanted - count|)
};

// `generator` is the grid's T, `count` its copies in `mesh`, `wanted` >= 1 the copies to make.
// FAILED_PRECONDITION (naming the step) when the current shape has no insert or delete under T
// (a grid cannot shrink below the elements its delete needs); INVALID_ARGUMENT for bad
// arguments; CANCELLED when stopped.
StatusOr<GridResize> ResizeOneGrid(const TriangleMesh& mesh, const RigidTransform& generator, int count, int wanted,
                                   const GridResizeOptions& options, Progress& progress = NullProgress());

}  // namespace symscan
