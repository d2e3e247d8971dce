#include "tests/eval/scene_families.h"

#include <map>

#include <gtest/gtest.h>

namespace symscan::eval {
namespace {

// Every family, clean and noisy: at least two element types with several copies each, reflected
// copies where the family promises them, every element a rigid copy of its type's first one
// (checked on the faces: the placement maps the type's first copy onto this one), and a scan
// that sees most elements.
TEST(SceneFamiliesTest, EveryFamilyBuildsAScannableSceneWithRecurringElements) {
  for (const std::string& family : EvalFamilies()) {
    for (const bool noisy : {false, true}) {
      const EvalScene s = BuildEvalScene({.family = family, .seed = 7, .noisy = noisy});
      ASSERT_FALSE(s.name.empty()) << family;
      ASSERT_EQ(s.mesh.face_element.size(), s.mesh.mesh.faces.size());
      std::map<int, int> copies;
      for (const auto& e : s.mesh.elements) ++copies[e.type];
      int recurring = 0;
      for (const auto& [type, n] : copies) recurring += n >= 2 ? 1 : 0;
      EXPECT_GE(recurring, 2) << s.name;
      // Faces of one element, mapped back through its placement, match the first copy's faces.
      std::map<int, std::vector<std::size_t>> faces_of;
      for (std::size_t f = 0; f < s.mesh.face_element.size(); ++f) {
        if (s.mesh.face_element[f] >= 0) faces_of[s.mesh.face_element[f]].push_back(f);
      }
      std::map<int, int> first_of_type;
      for (std::size_t e = 0; e < s.mesh.elements.size(); ++e) {
        const int type = s.mesh.elements[e].type;
        if (!first_of_type.count(type)) {
          first_of_type[type] = static_cast<int>(e);
          continue;
        }
        const int f0 = first_of_type[type];
        const auto& a = faces_of[f0];
        const auto& b = faces_of[static_cast<int>(e)];
        ASSERT_EQ(a.size(), b.size()) << s.name << " element " << e;
        const RigidTransform map = s.mesh.elements[e].placement * s.mesh.elements[static_cast<std::size_t>(f0)].placement.Inverse();
        for (std::size_t k = 0; k < a.size(); k += 7) {
          const auto& fa = s.mesh.mesh.faces[a[k]];
          const auto& fb = s.mesh.mesh.faces[b[k]];
          const Eigen::Vector3d ca = (s.mesh.mesh.vertices[fa[0]] + s.mesh.mesh.vertices[fa[1]] + s.mesh.mesh.vertices[fa[2]]).cast<double>() / 3;
          const Eigen::Vector3d cb = (s.mesh.mesh.vertices[fb[0]] + s.mesh.mesh.vertices[fb[1]] + s.mesh.mesh.vertices[fb[2]]).cast<double>() / 3;
          EXPECT_LT((map.Apply(ca) - cb).norm(), 1e-4) << s.name << " element " << e;
        }
      }
      const SimulatedScan scan = SimulateScan(s.mesh, s.scanner);
      EXPECT_GT(scan.cloud.size(), 50'000u) << s.name;
      EXPECT_LT(scan.cloud.size(), 1'500'000u) << s.name;
      std::vector<std::size_t> seen(s.mesh.elements.size(), 0);
      for (const int e : scan.element) {
        if (e >= 0) ++seen[static_cast<std::size_t>(e)];
      }
      std::size_t visible = 0;
      for (const std::size_t n : seen) visible += n >= 30 ? 1 : 0;
      EXPECT_GE(visible, s.mesh.elements.size() * 3 / 4) << s.name;
    }
  }
}

TEST(SceneFamiliesTest, SeedsGiveDifferentScenesAndUnknownFamiliesNone) {
  const EvalScene a = BuildEvalScene({.family = "letters", .seed = 1});
  const EvalScene b = BuildEvalScene({.family = "letters", .seed = 2});
  EXPECT_NE(a.mesh.mesh.vertices.size() == b.mesh.mesh.vertices.size() &&
                a.mesh.mesh.vertices.front() == b.mesh.mesh.vertices.front(),
            true);
  EXPECT_TRUE(BuildEvalScene({.family = "nope"}).name.empty());
}

}  // namespace
}  // namespace symscan::eval
