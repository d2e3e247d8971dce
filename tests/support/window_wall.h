// WindowWall: a flat wall (z = 0) with a row of rectangular openings, the known-answer scene of
// the grammar tests (thesis 5.1.2: a row of windows gives insert and delete operations under
// the translation between neighbours).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "engine/core/rigid_transform.h"
#include "engine/core/triangle_mesh.h"
#include "tests/eval/labelled_mesh.h"

namespace symscan::testing {

struct WindowWallSpec {
  int count = 5;               // openings, one per bay
  double bay = 1.0;            // bay width; the wall is count x bay wide
  double height = 1.5;
  double window_bottom = 0.4, window_top = 1.1;
  std::vector<double> widths = {};  // per opening, centred in its bay; empty = 0.4 each
  Eigen::Vector3d offset = Eigen::Vector3d(0.013, 0.007, 0.0031);  // off the voxel grid
};

inline TriangleMesh WindowWall(const WindowWallSpec& spec) {
  std::vector<Eigen::Vector4d> openings;
  for (int k = 0; k < spec.count; ++k) {
    const double w = spec.widths.empty() ? 0.4 : spec.widths[k];
    const double c = (k + 0.5) * spec.bay;
    openings.emplace_back(c - w / 2, spec.window_bottom, c + w / 2, spec.window_top);
  }
  eval::LabelledMesh m;
  m.AddPanelWithOpenings(0, 0, spec.count * spec.bay, spec.height, openings, RigidTransform::Translation(spec.offset),
                         -1);
  return m.mesh;
}

// The same bays with the windows as frames standing `depth` proud of a plain wall (open boxes on
// the wall quad): geometry the chapter 4 detection validates (a flat wall with openings has no
// non-flat voxel to pin a match).
inline TriangleMesh BoxWall(const WindowWallSpec& spec, double depth = 0.06) {
  eval::LabelledMesh m;
  const RigidTransform to_scene = RigidTransform::Translation(spec.offset);
  const double width = spec.count * spec.bay;
  m.AddQuad({0, 0, 0}, {width, 0, 0}, {width, spec.height, 0}, {0, spec.height, 0}, to_scene, -1);
  for (int k = 0; k < spec.count; ++k) {
    const double w = spec.widths.empty() ? 0.4 : spec.widths[k];
    const double c = (k + 0.5) * spec.bay;
    const std::vector<Eigen::Vector2d> frame = {{c - w / 2, spec.window_bottom}, {c + w / 2, spec.window_bottom},
                                                {c + w / 2, spec.window_top}, {c - w / 2, spec.window_top}};
    m.AddConvexPrism(frame, 0, depth, to_scene, -1, /*open_bottom=*/true);
  }
  return m.mesh;
}

}  // namespace symscan::testing
