// Scenes with known symmetries for the tests of geometric validation and its parts
// (tests/engine/symmetry/geometric_validation_test.cpp, symmetry_grower_test.cpp,
// feature_evidence_test.cpp, enclosed_flat_fill_test.cpp): the glyph plate with the true maps
// between the copies of one glyph, and a grid of plain facade windows with the true maps
// between the windows.
#pragma once

#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "engine/core/rigid_transform.h"
#include "engine/spatial/kd_tree.h"
#include "tests/support/facade_scene.h"
#include "tests/support/glyph_plate.h"

namespace symscan::testing {

// The glyph plate (4 copies per type, one mirrored, a hole, noise 2 mm) and its type-0 copies.
class GlyphCopiesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    plate_ = GenerateGlyphPlate({.copies_per_type = 4, .mirrored_per_type = 1, .noise = 0.002, .seed = 5});
    tree_ = std::make_unique<KdTree>(plate_.cloud.positions);
    for (std::size_t g = 0; g < plate_.instances.size(); ++g)
      if (plate_.instances[g].type == 0) copies_.push_back(static_cast<int>(g));
  }
  // Transforms from copy copies_[0] to every other copy of the same glyph.
  std::vector<RigidTransform> TrueTransforms() const {
    std::vector<RigidTransform> t;
    const RigidTransform inv0 = plate_.instances[copies_[0]].transform.Inverse();
    for (std::size_t i = 1; i < copies_.size(); ++i) t.push_back(plate_.instances[copies_[i]].transform * inv0);
    return t;
  }
  Eigen::Vector3d Reference() const {
    return plate_.instances[copies_[0]].transform.Apply(Eigen::Vector3d(0, 0, 0.1));  // centre of the top face
  }
  GlyphPlate plate_;
  std::unique_ptr<KdTree> tree_;
  std::vector<int> copies_;
};

// A 3 x 3 grid of plain windows (3 stations, no trees) at range noise `noise`.
inline FacadeScene WindowGridScene(double noise) {
  return GenerateFacadeScene({.points = 400'000, .floors = 3, .windows_per_floor = 3, .second_type = false,
                              .balcony_fraction = 0, .cornice = false, .trees = 0, .stations = 3, .noise = noise,
                              .seed = 3});
}

// The scene's plain windows and the true maps from the first window to the others.
inline void PlainWindows(const FacadeScene& scene, std::vector<int>& windows, std::vector<RigidTransform>& transforms) {
  for (std::size_t e = 0; e < scene.elements.size(); ++e)
    if (scene.elements[e].type == FacadeElementType::kWindow) windows.push_back(static_cast<int>(e));
  for (std::size_t i = 1; i < windows.size(); ++i)
    transforms.push_back(RigidTransform::Translation(scene.elements[windows[i]].offset - scene.elements[windows[0]].offset));
}

// The window grid at 2 mm noise, its nine windows and the maps from the first.
class WindowGridTest : public ::testing::Test {
 protected:
  void SetUp() override {
    PlainWindows(scene, windows, transforms);
    ASSERT_EQ(windows.size(), 9u);
  }
  const FacadeScene scene = WindowGridScene(0.002);
  const KdTree tree{scene.cloud.positions};
  std::vector<int> windows;
  std::vector<RigidTransform> transforms;
};

}  // namespace symscan::testing
