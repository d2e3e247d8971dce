// KeepFeatureEvidence, the feature-evidence rule of geometric validation: directly on validated
// symmetries built by hand, and through ValidateSymmetry on the glyph plate.
#include "engine/symmetry/feature_evidence.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"
#include "tests/support/validation_scenes.h"

namespace symscan {
namespace {

using FeatureEvidenceTest = testing::GlyphCopiesTest;

// Only non-flat urshape voxels are evidence (ValidationOptions::min_feature_voxels): a patch of
// bare plate maps onto bare plate under a shift, and is no symmetry.
TEST_F(FeatureEvidenceTest, BarePlateUnderAShiftIsNoSymmetry) {
  std::vector<Eigen::Vector3f> glyph_points;
  for (std::size_t i = 0; i < plate_.cloud.size(); ++i)
    if (plate_.label[i] >= 0) glyph_points.push_back(plate_.cloud.positions[i]);
  const KdTree glyphs(glyph_points);
  // The plate point furthest from every glyph.
  std::vector<Neighbor> nb;
  float best = 0;
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < plate_.cloud.size(); i += 7) {
    if (plate_.label[i] >= 0) continue;
    glyphs.Knn(plate_.cloud.positions[i], 1, nb);
    if (!nb.empty() && nb[0].second > best) best = nb[0].second, reference = plate_.cloud.positions[i].cast<double>();
  }
  ASSERT_GT(std::sqrt(best), 0.3f);
  const std::vector<RigidTransform> shift = {RigidTransform::Translation({0.05, 0.03, 0})};
  auto v = ValidateSymmetry(plate_.cloud, *tree_, {}, reference, shift, 0.009, {});
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_EQ(v->instances.size(), 1u);
  EXPECT_EQ(CoveredPoints(*v), 0u);
  ValidationOptions thesis;
  thesis.min_feature_voxels = 0;
  thesis.min_feature_support = 0;
  auto t = ValidateSymmetry(plate_.cloud, *tree_, {}, reference, shift, 0.009, thesis);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->instances.size(), 2u);
  EXPECT_GT(CoveredPoints(*t), 0u);
}

// An instance whose glyph is missing from the scan (its voxels are holes, within the 30 % the
// thesis allows) matches only on the flat plate around it: it is dropped
// (ValidationOptions::min_feature_support), the others stay.
TEST_F(FeatureEvidenceTest, AnInstanceWithoutItsFeaturesIsDropped) {
  const int missing = copies_[2];
  PointCloud cut;
  for (std::size_t i = 0; i < plate_.cloud.size(); ++i) {
    if (plate_.label[i] == missing) continue;
    cut.positions.push_back(plate_.cloud.positions[i]);
    cut.normals.push_back(plate_.cloud.normals[i]);
  }
  const KdTree tree(cut.positions);
  const auto transforms = TrueTransforms();  // to copies_[1], copies_[2], copies_[3]
  auto v = ValidateSymmetry(cut, tree, {}, Reference(), transforms, 0.009, {});
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_EQ(v->instances.size(), 3u);
  EXPECT_EQ(v->dropped_for_evidence, 1u);
  const Eigen::Vector3d gone = transforms[1].Apply(Reference());
  for (const auto& t : v->instances) EXPECT_GT((t.Apply(Reference()) - gone).norm(), 0.1);
  ValidationOptions thesis;
  thesis.min_feature_support = 0;
  auto t = ValidateSymmetry(cut, tree, {}, Reference(), transforms, 0.009, thesis);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->instances.size(), 4u);
}

// A hand-made validated symmetry over a 40 x 40 plane: `k` instances, instance i claiming
// points [100 i, 100 i + 100), the urshape = instance 0's points.
ValidatedSymmetry Validated(const PointCloud& cloud, std::size_t k, std::size_t feature_voxels) {
  ValidatedSymmetry v;
  std::vector<std::pair<std::uint32_t, std::int32_t>> entries;
  for (std::size_t i = 0; i < k; ++i) {
    v.instances.push_back(RigidTransform::Translation({0.1 * static_cast<double>(i), 0, 0}));
    v.instance_points.push_back(100);
    v.instance_blocks.push_back(i);
    for (std::uint32_t p = 0; p < 100; ++p) entries.emplace_back(static_cast<std::uint32_t>(100 * i) + p, static_cast<std::int32_t>(i));
  }
  for (std::uint32_t p = 0; p < 100; ++p) v.urshape_points.push_back(p);
  v.point_instance = PointLabels(cloud.size(), std::move(entries));
  v.urshape_voxels = 20;
  v.filled_voxels = 2;
  v.feature_voxels = feature_voxels;
  return v;
}

PointCloud Plane() { return testing::SamplePlane(0.4, 0.4, {.spacing = 0.01}); }

TEST(KeepFeatureEvidenceTest, AFlatOnlyUrshapeIsDroppedAndEveryLabelCleared) {
  const PointCloud cloud = Plane();
  ASSERT_GE(cloud.size(), 400u);
  ValidatedSymmetry v = Validated(cloud, 3, 0);
  KeepFeatureEvidence(cloud, {0, 0, 0}, 0.01, {}, v);
  EXPECT_EQ(v.instances.size(), 1u);
  EXPECT_EQ(v.instance_points, std::vector<std::size_t>{0});
  EXPECT_EQ(v.instance_blocks.size(), 1u);
  EXPECT_TRUE(v.urshape_points.empty());
  EXPECT_EQ(v.point_instance.labelled(), 0u);
  EXPECT_EQ(v.urshape_voxels, 0u);
  EXPECT_EQ(v.filled_voxels, 0u);
  EXPECT_EQ(v.dropped_for_evidence, 2u);
  EXPECT_EQ(CoveredPoints(v), 0u);
}

TEST(KeepFeatureEvidenceTest, AnUnsupportedInstanceIsDroppedAndTheOthersRenumbered) {
  const PointCloud cloud = Plane();
  ValidatedSymmetry v = Validated(cloud, 3, 10);
  // Instance 1 agreed at 2 of the 10 non-flat voxels (< min_feature_support 0.5), instance 2 at 9.
  KeepFeatureEvidence(cloud, {10, 2, 9}, 0.01, {}, v);
  ASSERT_EQ(v.instances.size(), 2u);
  EXPECT_DOUBLE_EQ(v.instances[1].translation().x(), 0.2);  // the old instance 2
  EXPECT_EQ(v.instance_blocks, (std::vector<std::size_t>{0, 2}));
  EXPECT_EQ(v.dropped_for_evidence, 1u);
  EXPECT_EQ(v.point_instance.labelled(), 200u);
  EXPECT_EQ(v.point_instance[150], -1);  // instance 1's points are free again
  EXPECT_EQ(v.point_instance[50], 0);
  EXPECT_EQ(v.point_instance[250], 1);
  EXPECT_EQ(v.urshape_voxels, 20u);      // the urshape stays
}

TEST(KeepFeatureEvidenceTest, SupportedInstancesStayAsTheyAre) {
  const PointCloud cloud = Plane();
  ValidatedSymmetry v = Validated(cloud, 3, 10);
  const PointLabels before = v.point_instance;
  KeepFeatureEvidence(cloud, {10, 5, 9}, 0.01, {}, v);
  EXPECT_EQ(v.instances.size(), 3u);
  EXPECT_EQ(v.dropped_for_evidence, 0u);
  EXPECT_TRUE(v.point_instance == before);
}

TEST(KeepFeatureEvidenceTest, WhenOnlyTheIdentityWouldRemainAllIsCleared) {
  const PointCloud cloud = Plane();
  ValidatedSymmetry v = Validated(cloud, 2, 10);
  KeepFeatureEvidence(cloud, {10, 1}, 0.01, {}, v);
  EXPECT_EQ(v.instances.size(), 1u);
  EXPECT_EQ(v.point_instance.labelled(), 0u);
  EXPECT_TRUE(v.urshape_points.empty());
}

// A patch of plane pins no transform (it slides within itself): with min_feature_constraint
// checked, it is dropped although it has non-flat voxels.
TEST(KeepFeatureEvidenceTest, AnUrshapeThatDoesNotPinTheTransformIsDropped) {
  const PointCloud cloud = Plane();
  ValidatedSymmetry v = Validated(cloud, 2, 10);
  ValidationOptions o;
  o.min_feature_constraint = 0.1;
  KeepFeatureEvidence(cloud, {10, 10}, 0.01, o, v);
  EXPECT_LT(v.feature_constraint, 0.1);
  EXPECT_EQ(v.instances.size(), 1u);
  EXPECT_EQ(v.dropped_for_evidence, 1u);
}

}  // namespace
}  // namespace symscan
