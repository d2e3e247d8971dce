// A window wall with its grammar under the bay translation: the known-answer exemplar of the
// grammar operation tests (apply, vary, resize).
#pragma once

#include <optional>
#include <utility>

#include "engine/core/status.h"
#include "engine/grammar/check_r_similarity.h"
#include "engine/grammar/extract_grammar.h"
#include "engine/grammar/mesh_voxel_geometry.h"
#include "tests/support/window_wall.h"

namespace symscan::testing {

struct WindowWallGrammar {
  TriangleMesh exemplar;
  std::optional<MeshVoxelGeometry> geometry;
  ShapeGrammar grammar;
  double r = 0;  // the default r of the exemplar; the grid is r / 4
};

inline StatusOr<WindowWallGrammar> BuildWindowWallGrammar(const WindowWallSpec& spec) {
  WindowWallGrammar a;
  a.exemplar = WindowWall(spec);
  a.r = DefaultSimilarityRadius(a.exemplar);
  SYMSCAN_ASSIGN_OR_RETURN(MeshVoxelGeometry g, MeshVoxelGeometry::Build(a.exemplar, {.voxel_size = a.r / 4}));
  a.geometry.emplace(std::move(g));
  SYMSCAN_ASSIGN_OR_RETURN(a.grammar, ExtractGrammar(*a.geometry, {RigidTransform::Translation(Eigen::Vector3d(spec.bay, 0, 0))},
                                                     {.symmetry = {.r = a.r}}));
  return a;
}

// The extent of a mesh along x (the wall's length).
inline double MeshWidthX(const TriangleMesh& m) {
  float lo = 1e30f, hi = -1e30f;
  for (const auto& v : m.vertices) lo = std::min(lo, v.x()), hi = std::max(hi, v.x());
  return hi - lo;
}

}  // namespace symscan::testing
