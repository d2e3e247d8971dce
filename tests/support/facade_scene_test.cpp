// The facade and street generators' ground truth: every element is scanned, labels match the element
// boxes, occlusion makes holes where the geometry says it must, and density falls with range.
#include "tests/support/facade_scene.h"

#include <gtest/gtest.h>

#include <map>

namespace symscan::testing {
namespace {

// Every labelled point lies in its element's box (2 cm tolerance: noise); every element holds
// more than `min_points` samples.
void ExpectLabelsInsideBoxes(const FacadeScene& s, int min_points) {
  std::vector<int> count(s.elements.size(), 0);
  for (std::size_t i = 0; i < s.cloud.size(); ++i) {
    const int l = s.label[i];
    if (l < 0) continue;
    ++count[static_cast<std::size_t>(l)];
    const auto& e = s.elements[static_cast<std::size_t>(l)];
    const Eigen::Vector3d p = s.cloud.positions[i].cast<double>();
    EXPECT_TRUE((p.array() >= e.lo.array() - 0.02).all() && (p.array() <= e.hi.array() + 0.02).all()) << i;
  }
  for (std::size_t e = 0; e < count.size(); ++e) EXPECT_GT(count[e], min_points) << "element " << e;
}

TEST(FacadeSceneTest, ElementsAreLabelledAndTypedAsDesigned) {
  const FacadeScene s = GenerateFacadeScene({.points = 400'000, .seed = 3});
  ASSERT_EQ(s.cloud.size(), 400'000u);
  ASSERT_EQ(s.label.size(), s.cloud.size());
  std::map<FacadeElementType, int> types;
  for (const auto& e : s.elements) ++types[e.type];
  EXPECT_EQ(types[FacadeElementType::kDoor], 1);
  EXPECT_EQ(types[FacadeElementType::kGroundWindow], 5);
  EXPECT_EQ(types[FacadeElementType::kWindow] + types[FacadeElementType::kBalconyWindow], 18);
  EXPECT_GT(types[FacadeElementType::kBalconyWindow], 0);
  ExpectLabelsInsideBoxes(s, 300);
  // Offsets are relative to the type's first instance.
  EXPECT_TRUE(s.elements[0].offset.isZero());
}

TEST(FacadeSceneTest, TreesAndProtrusionsOccludeTheWall) {
  const FacadeScene with = GenerateFacadeScene({.points = 300'000, .trees = 2, .seed = 4});
  const FacadeScene without = GenerateFacadeScene({.points = 300'000, .balcony_fraction = 0, .cornice = false, .trees = 0, .seed = 4});
  ASSERT_EQ(with.trunks.size(), 2u);
  EXPECT_GT(with.occluded, 3000u);
  EXPECT_LT(without.occluded, with.occluded);
  // No point is seen through a trunk, though the same wall region is scanned without trees.
  auto shadowed = [&](const Eigen::Vector3f& p) {
    const Eigen::Vector3d s = *with.cloud.scanner_position;
    for (const Trunk& t : with.trunks) {
      const Eigen::Vector2d s2(s.x(), s.y()), d2 = Eigen::Vector2d(p.x(), p.y()) - s2, c2(t.x, t.y);
      const double tt = (c2 - s2).dot(d2) / d2.squaredNorm();
      if (tt > 0 && tt < 1 && (s2 + tt * d2 - c2).norm() < t.radius) return true;
    }
    return false;
  };
  std::size_t seen_through = 0, would_be_there = 0;
  for (const auto& p : with.cloud.positions) seen_through += shadowed(p) ? 1 : 0;
  for (const auto& p : without.cloud.positions) would_be_there += shadowed(p) ? 1 : 0;
  EXPECT_EQ(seen_through, 0u);
  EXPECT_GT(would_be_there, 2000u);
}

TEST(FacadeSceneTest, DensityFallsWithRange) {
  const FacadeScene sc = GenerateFacadeScene({.points = 300'000, .trees = 0, .seed = 5});
  const Eigen::Vector3d s = *sc.cloud.scanner_position;
  std::size_t near = 0, far = 0;
  for (const auto& p : sc.cloud.positions) {
    if (std::fabs(p.y()) > 0.01f) continue;
    const double dx = std::fabs(p.x() - s.x());
    if (dx < 1.0 && p.z() > 4 && p.z() < 5) ++near;
    if (dx > 6.0 && dx < 7.0 && p.z() > 4 && p.z() < 5) ++far;
  }
  EXPECT_GT(near, far * 1.2) << near << " vs " << far;
}

// The city-block scene: buildings of three designs along one street, each element labelled
// inside its box, offsets within one design and type, every building scanned.
TEST(StreetSceneTest, BuildingsOfThreeDesignsAreLabelledAlongTheStreet) {
  const FacadeScene s = GenerateStreetScene({.points = 600'000, .buildings = 4, .seed = 2});
  ASSERT_EQ(s.cloud.size(), 600'000u);
  ASSERT_EQ(s.label.size(), s.cloud.size());
  std::map<int, int> per_design;
  std::map<std::pair<int, FacadeElementType>, int> first;
  for (std::size_t e = 0; e < s.elements.size(); ++e) {
    const auto& el = s.elements[e];
    ++per_design[el.design];
    // The first element of each design and type is its reference (offset zero).
    if (first.emplace(std::make_pair(el.design, el.type), static_cast<int>(e)).second) {
      EXPECT_TRUE(el.offset.isZero()) << e;
    }
  }
  EXPECT_EQ(per_design.size(), 3u);  // designs 0, 1, 2, 0
  ExpectLabelsInsideBoxes(s, 100);
  float x_max = -1e30f;
  for (const auto& p : s.cloud.positions) x_max = std::max(x_max, p.x());
  // Four buildings of 4-8 bays (2-3 m) with gaps: the street is longer than one facade.
  EXPECT_GT(x_max, 30.0f);
  EXPECT_FALSE(s.cloud.scanner_position.has_value());  // several stations
}

}  // namespace
}  // namespace symscan::testing
