// Single objects with known global mirror planes, for the evaluation of FindGlobalReflections
// (engine/symmetry/global_reflections.h). Each object is built from mesh parts in its own frame,
// where its mirror planes are known exactly, then placed under a random rigid motion drawn from
// `pose_seed` and scanned by the scanner simulation from three stations around and above it.
//
// Objects:
//   chair    seat, four legs, a backrest: one plane
//   table    a 1.2 x 0.7 m top on four legs: two planes (and a half turn, which is no mirror)
//   mug      a 48-sided body with a handle: one plane
//   stool    a round seat on three legs: three planes
//   vase     a surface of revolution (96 sides): every plane through its axis
//   bracket  an L-profile with a gusset and two bolt holes' bosses: one plane
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tests/eval/labelled_mesh.h"
#include "tests/eval/scanner_simulation.h"

namespace symscan::eval {

struct TruePlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  // unit; {x : normal . x = offset}, scene frame
  double offset = 0;
};

struct SingleObject {
  std::string name;                   // e.g. "mug/pose 3/noisy"
  LabelledMesh mesh;                  // every face background (-1)
  ScannerOptions scanner;
  std::vector<TruePlane> planes;      // the discrete mirror planes
  bool axial = false;                 // a surface of revolution: every plane through the axis
  Eigen::Vector3d axis_point = Eigen::Vector3d::Zero(), axis_direction = Eigen::Vector3d::UnitZ();
  double diagonal = 0;                // of the object's bounds
};

struct SingleObjectOptions {
  std::string object = "chair";
  std::uint64_t pose_seed = 1;
  // Range noise of 0.2 % of the object's diagonal (otherwise none).
  bool noisy = false;
};

const std::vector<std::string>& SingleObjectNames();
// Fails (empty name) for an unknown object.
SingleObject BuildSingleObject(const SingleObjectOptions& options);

}  // namespace symscan::eval
