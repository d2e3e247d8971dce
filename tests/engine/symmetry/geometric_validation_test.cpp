// Geometric validation (thesis 4.4) with the generators' true transforms: the glyph plate and a facade.
#include "engine/symmetry/geometric_validation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "tests/support/facade_scene.h"
#include "tests/support/validation_scenes.h"

namespace symscan {
namespace {

using ValidationTest = testing::GlyphCopiesTest;

TEST_F(ValidationTest, TrueTransformsRecoverEveryCopyDisjointly) {
  auto v = ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), TrueTransforms(), 0.009, {});
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  ASSERT_EQ(v->instances.size(), copies_.size());
  std::size_t glyph_points = 0, recalled = 0, labelled_glyph = 0, correct = 0, other_type_labelled = 0, other_type = 0;
  for (std::size_t p = 0; p < plate_.cloud.size(); ++p) {
    const int g = plate_.label[p];
    const int inst = v->point_instance[p];
    if (g >= 0 && plate_.instances[g].type != 0) {
      ++other_type;
      other_type_labelled += inst >= 0 ? 1 : 0;
      continue;
    }
    if (g >= 0) {
      ++glyph_points;
      if (inst >= 0 && copies_[inst] == g) ++recalled;
    }
    if (inst >= 0 && g >= 0) {
      ++labelled_glyph;
      correct += copies_[inst] == g ? 1 : 0;
    }
  }
  for (std::size_t i = 0; i < copies_.size(); ++i) {
    std::size_t n = 0, hit = 0;
    for (std::size_t p = 0; p < plate_.cloud.size(); ++p)
      if (plate_.label[p] == copies_[i]) ++n, hit += v->point_instance[p] == static_cast<int>(i) ? 1 : 0;
    std::printf("  copy %d (%s%s): recall %.3f of %zu points\n", copies_[i], plate_.instances[copies_[i]].transform.is_reflection() ? "mirrored" : "proper",
                plate_.instances[copies_[i]].has_hole ? ", hole" : "", static_cast<double>(hit) / n, n);
  }
  const double recall = static_cast<double>(recalled) / glyph_points;
  const double precision = static_cast<double>(correct) / std::max<std::size_t>(1, labelled_glyph);
  std::printf("validation: recall %.3f precision %.3f, %zu urshape voxels, other glyph labelled %.3f\n", recall, precision,
              v->urshape_voxels, static_cast<double>(other_type_labelled) / other_type);
  EXPECT_GE(recall, 0.9);
  EXPECT_GE(precision, 0.98);
  EXPECT_LE(static_cast<double>(other_type_labelled) / other_type, 0.05);
  for (std::size_t i = 0; i < v->instances.size(); ++i) EXPECT_GT(v->instance_points[i], 1000u) << "instance " << i;
}

TEST_F(ValidationTest, WrongTransformsDoNotValidate) {
  auto truth = TrueTransforms();
  std::vector<RigidTransform> wrong;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (const auto& t : truth) wrong.push_back(*RigidTransform::FromLinearTranslation(t.linear() * r, t.translation()));
  auto v = ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), wrong, 0.009, {});
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  std::size_t glyph_points = 0, labelled = 0;
  for (std::size_t p = 0; p < plate_.cloud.size(); ++p) {
    const int g = plate_.label[p];
    if (g < 0 || plate_.instances[g].type != 0) continue;
    ++glyph_points;
    labelled += v->point_instance[p] >= 0 ? 1 : 0;
  }
  EXPECT_LT(static_cast<double>(labelled) / glyph_points, 0.3);
}

TEST_F(ValidationTest, FreePointRefreshRebuildsOnlyPastTheFraction) {
  std::vector<std::int32_t> claimed(plate_.cloud.size(), -1);
  auto index = BuildValidationIndex(plate_.cloud, *tree_, {}, 0.009, 3);
  ASSERT_TRUE(index.ok());
  auto r = RefreshFreePoints(**index, claimed, 0.2);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(*r);  // nothing claimed
  for (std::size_t p = 0; p < claimed.size() / 2; ++p) claimed[p] = 1;
  r = RefreshFreePoints(**index, claimed, 0.2);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(*r);
  EXPECT_EQ((*index)->free_points.size(), claimed.size() - claimed.size() / 2);
  EXPECT_EQ((*index)->free_points.front(), claimed.size() / 2);
  claimed[claimed.size() / 2] = 1;  // one more: far below 20 % of the tree
  r = RefreshFreePoints(**index, claimed, 0.2);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(*r);
  std::vector<std::int32_t> other(plate_.cloud.size(), -1);
  EXPECT_EQ(RefreshFreePoints(**index, other, 0.2).status().code(), StatusCode::kInvalidArgument);
  std::vector<std::int32_t> short_claims(10, -1);
  EXPECT_EQ(RefreshFreePoints(**index, short_claims, 0.2).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(RefreshFreePoints(**index, claimed, 0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(RefreshFreePoints(**index, claimed, 1.5).status().code(), StatusCode::kInvalidArgument);
}

TEST_F(ValidationTest, BadArguments) {
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), {}, 0.009, {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), TrueTransforms(), -1, {}).status().code(), StatusCode::kInvalidArgument);
  ValidationOptions o;
  o.max_outlier_fraction = 1.5;
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), TrueTransforms(), 0.009, o).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {1, 2}, Reference(), TrueTransforms(), 0.009, {}).status().code(), StatusCode::kInvalidArgument);
  o = {};
  o.max_flat_bridge = -1;
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), TrueTransforms(), 0.009, o).status().code(), StatusCode::kInvalidArgument);
}

// The generator's true window transforms on a 3-station facade: which parts of the windows does
// validation keep? Frames and reveals are where the plane fits mix surfaces, and where range and
// occlusion sample each surface differently per instance. Thesis settings against ours.
TEST(ValidationFacadeTest, TrueTransformsKeepFramesAndRevealsNotOnlyPanes) {
  const testing::FacadeScene scene = testing::GenerateFacadeScene({.points = 1'000'000, .stations = 3, .seed = 2});
  const KdTree tree(scene.cloud.positions);
  std::vector<int> windows;
  std::vector<char> is_window(scene.elements.size(), 0);
  for (std::size_t e = 0; e < scene.elements.size(); ++e)
    if (scene.elements[e].type == testing::FacadeElementType::kWindow) windows.push_back(static_cast<int>(e)), is_window[e] = 1;
  ASSERT_GE(windows.size(), 8u);
  std::vector<RigidTransform> transforms;
  for (std::size_t i = 1; i < windows.size(); ++i)
    transforms.push_back(RigidTransform::Translation(scene.elements[windows[i]].offset - scene.elements[windows[0]].offset));
  // Inside the top-left corner of the first window's frame (bounding box: sill to lintel top).
  const testing::FacadeElement& w0 = scene.elements[windows[0]];
  const Eigen::Vector3d reference(0.5 * (w0.lo.x() + w0.hi.x()) - 0.64, -0.03, w0.hi.z() - 0.04);
  const double epsilon_res = 0.0138;  // the pipeline's estimate on this scene
  enum Part { kFrame, kReveal, kPane, kWall, kParts };
  auto part_of = [&](std::size_t p) {
    const int e = scene.label[p];
    if (e < 0) return kWall;
    if (!is_window[e]) return kParts;
    const float y = scene.cloud.positions[p].y();  // wall plane y = 0, pane at y = 0.25
    return y < -0.003f ? kFrame : (y > 0.24f ? kPane : kReveal);
  };
  auto run = [&](const ValidationOptions& o, const char* name) {
    std::array<double, kParts> total{}, hit{};
    auto index = BuildValidationIndex(scene.cloud, tree, o, epsilon_res, 18);
    EXPECT_TRUE(index.ok()) << index.status().ToString();
    if (!index.ok()) return hit;
    auto v = ValidateSymmetry(**index, {}, reference, transforms, epsilon_res, o);
    EXPECT_TRUE(v.ok()) << v.status().ToString();
    if (!v.ok()) return hit;
    for (std::size_t p = 0; p < scene.cloud.size(); ++p) {
      const int part = part_of(p);
      if (part == kParts) continue;
      total[part] += 1;
      hit[part] += v->point_instance[p] >= 0 ? 1 : 0;
    }
    for (int i = 0; i < kParts; ++i) hit[i] /= std::max(1.0, total[i]);
    std::printf("%s: frame %.3f, reveal %.3f, pane %.3f of their points labelled; wall %.3f\n", name, hit[kFrame],
                hit[kReveal], hit[kPane], hit[kWall]);
    return hit;
  };
  ValidationOptions thesis;
  thesis.fit_spacing_res = 0;  // count-weighted fits (a random subset keeps the scan's densities)
  thesis.offset_spread = 0;
  const auto before = run(thesis, "thesis plane comparison");
  const auto after = run({}, "density-equalised fits, spread-aware offsets, reference by consensus");
  EXPECT_GT(after[kFrame], 0.7);
  EXPECT_GT(after[kReveal], 0.9);
  EXPECT_GT(after[kPane], 0.95);
  EXPECT_GT(after[kFrame], before[kFrame] + 0.15);
  EXPECT_LT(after[kWall], 0.4);  // the wall is background; a band around each window is expected
}

}  // namespace
}  // namespace symscan
