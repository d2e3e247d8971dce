// LabelledMesh: a scene assembled from triangle-mesh parts, each face carrying the element it
// belongs to, for the evaluation that detection is not tuned on. An element is one copy of a
// recurring part (a window, a glyph, a baluster); copies of one type are the same geometry under
// a rigid motion, reflections included. Faces of no element (wall, plate, floor) are background.
//
// Part builders append geometry in a part frame and map it into the scene by a RigidTransform;
// a reflection reverses the winding so normals keep pointing outwards.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/core/rigid_transform.h"
#include "engine/core/triangle_mesh.h"

namespace symscan::eval {

struct Element {
  int type = 0;             // index into LabelledMesh::type_names
  RigidTransform placement;  // type frame -> scene (reflections included)
};

struct LabelledMesh {
  TriangleMesh mesh;
  std::vector<int> face_element;       // per face: index into elements, or -1 (background)
  std::vector<Element> elements;
  std::vector<std::string> type_names;

  int AddType(const std::string& name);
  int AddElement(int type, const RigidTransform& placement);
  // Appends a triangle given in part coordinates, mapped by `to_scene`; counter-clockwise as
  // seen from outside the part (the winding is flipped for reflections).
  void AddTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                   const RigidTransform& to_scene, int element);
  // A planar quad a-b-c-d, counter-clockwise from outside.
  void AddQuad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Eigen::Vector3d& d,
               const RigidTransform& to_scene, int element);
  // An axis-aligned box [lo, hi] in part coordinates, all six faces outward.
  void AddBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const RigidTransform& to_scene, int element);
  // A prism over a simple polygon in the part's xy plane (counter-clockwise), from z0 to z1,
  // with top, bottom (unless `open_bottom`) and side faces. The polygon must be convex (the
  // caps are fan-triangulated).
  void AddConvexPrism(const std::vector<Eigen::Vector2d>& polygon, double z0, double z1, const RigidTransform& to_scene,
                      int element, bool open_bottom = false);
  // A cylinder of radius r about the part's z axis from z0 to z1 with `segments` sides, capped.
  void AddCylinder(double r, double z0, double z1, int segments, const RigidTransform& to_scene, int element);
  // A glyph of a pixel font extruded from z = 0 to `height`: `rows` top to bottom, '#' = filled
  // cell of `cell` x `cell`; cell (col, row) spans x in [col, col+1] cell, y in [-(row+1), -row]
  // cell. Top faces and the walls between filled and empty cells; no bottom.
  void AddPixelGlyph(const std::vector<std::string>& rows, double cell, double height, const RigidTransform& to_scene,
                     int element);
  // A flat rectangular panel [x0, x1] x [y0, y1] at z = 0 facing +z, with rectangular openings
  // (x0, y0, x1, y1 each) cut out exactly (the panel is split on the openings' coordinates).
  void AddPanelWithOpenings(double x0, double y0, double x1, double y1, const std::vector<Eigen::Vector4d>& openings,
                            const RigidTransform& to_scene, int element);
  // A plate [x0, x1] x [y0, y1], top at z = 0 facing +z and `thickness` deep, with circular
  // holes (cx, cy, r) through it (their walls included). Each hole sits in a square tile of
  // side `tile` whose triangulation conforms to the circle; tiles must not overlap.
  void AddPlateWithHoles(double x0, double y0, double x1, double y1, double thickness,
                         const std::vector<Eigen::Vector3d>& holes, double tile, const RigidTransform& to_scene,
                         int element);
};

}  // namespace symscan::eval
