// Scene families for the evaluation detection is not tuned on. Each family builds a scene from
// mesh parts under rigid motions (reflections included) with a per-face element label, and a
// scanner set-up; `seed` draws the layout, the rotations, the part dimensions and the stations,
// so different seeds are different scenes. None of this shares code with the generators the
// detector's own tests use (tests/support/).
//
// Families:
//   letters     extruded pixel-font letters (two types, 6 and 5 copies, random in-plane
//               rotations, every third mirrored) standing 3 cm proud of a plate with round holes
//   facade      a wall with two window types, doors, balconies, the right half mirrored
//   mechanical  flanges with bolt circles of hex bolts, and asymmetric brackets, on a base plate
//   furniture   chairs and stools at random positions and headings on a floor, a shelf of crates
//   thin        a railing of thin balusters with posts, and a stack of blind slats
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tests/eval/labelled_mesh.h"
#include "tests/eval/scanner_simulation.h"

namespace symscan::eval {

struct EvalSceneOptions {
  std::string family = "letters";
  std::uint64_t seed = 1;
  bool noisy = false;  // range noise of 0.5 x nominal spacing and missing-data holes
};

struct EvalScene {
  std::string name;              // e.g. "letters/seed 3/noisy"
  LabelledMesh mesh;
  ScannerOptions scanner;
  double nominal_spacing = 0;    // ray spacing at the scene's typical range (scene units)
};

const std::vector<std::string>& EvalFamilies();
// Fails (empty name) for an unknown family.
EvalScene BuildEvalScene(const EvalSceneOptions& options);

}  // namespace symscan::eval
