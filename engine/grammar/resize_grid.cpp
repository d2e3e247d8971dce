#include "engine/grammar/resize_grid.h"

#include <cstdlib>
#include <string>
#include <utility>

#include "engine/grammar/apply_shape_operation.h"
#include "engine/grammar/mesh_voxel_geometry.h"
#include "engine/grammar/same_transformation.h"

namespace symscan {

Status GridResizeOptions::Validate() const {
  SYMSCAN_RETURN_IF_ERROR(grammar.Validate());
  if (!(voxel_size > 0)) return InvalidArgumentError("GridResizeOptions.voxel_size must be > 0");
  if (max_steps < 1) return InvalidArgumentError("GridResizeOptions.max_steps must be >= 1");
  return Status::Ok();
}

StatusOr<GridResize> ResizeOneGrid(const TriangleMesh& mesh, const RigidTransform& generator, int count, int wanted,
                                   const GridResizeOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (count < 1) return InvalidArgumentError("ResizeOneGrid: the grid's count must be >= 1");
  if (wanted < 1) return InvalidArgumentError("ResizeOneGrid: the wanted count must be >= 1");
  if (std::abs(wanted - count) > options.max_steps)
    return InvalidArgumentError("ResizeOneGrid: " + std::to_string(std::abs(wanted - count)) + " steps, more than max_steps " +
                                std::to_string(options.max_steps));
  const ShapeOperationType type = wanted > count ? ShapeOperationType::kInsert : ShapeOperationType::kDelete;
  GridResize out;
  out.mesh = mesh;
  for (int now = count; now != wanted; now += wanted > count ? 1 : -1) {
    if (progress.was_interrupted()) return CancelledError("ResizeOneGrid: cancelled");
    SYMSCAN_ASSIGN_OR_RETURN(const MeshVoxelGeometry g, MeshVoxelGeometry::Build(out.mesh, {.voxel_size = options.voxel_size}));
    SYMSCAN_ASSIGN_OR_RETURN(const ShapeGrammar grammar, ExtractGrammar(g, {generator}, options.grammar));
    const GrammarDockingSite* chosen = nullptr;
    for (const GrammarDockingSite& site : grammar.sites) {
      if (site.type != type) continue;
      if (!SameTransformation(grammar.transformations[static_cast<std::size_t>(site.transformation)], generator, g.bbox_min(),
                              g.bbox_max(), options.voxel_size))
        continue;
      chosen = &site;
      break;
    }
    if (chosen == nullptr)
      return FailedPreconditionError("ResizeOneGrid: no " + std::string(ShapeOperationTypeName(type)) +
                                     " operation under the grid's generator at count " + std::to_string(now));
    SYMSCAN_ASSIGN_OR_RETURN(out.mesh, ApplyShapeOperation(out.mesh, g, *chosen, generator, progress));
    ++out.steps;
  }
  return out;
}

}  // namespace symscan
