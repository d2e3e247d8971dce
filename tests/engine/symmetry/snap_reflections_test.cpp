// SnapToGlobalReflections: a mirrored instance whose map is a degree off the scan's mirror plane,
// with a slide along it, takes the plane's pure reflection; a plane far from the map's plane, an
// axial family or a map that is a rotation are left alone; bad inputs are refused by name.
#include "engine/symmetry/snap_reflections.h"

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

constexpr double kSpacing = 0.01;

class SnapReflectionsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // A chiral block right of the plane x = 0.02 and its mirror image left of it.
    const testing::SampleOptions o{.spacing = kSpacing};
    PointCloud half;
    auto add = [&](const PointCloud& part, const Eigen::Vector3f& at) {
      for (std::size_t i = 0; i < part.size(); ++i) {
        half.positions.push_back(part.positions[i] + at);
        half.normals.push_back(part.normals[i]);
      }
    };
    add(testing::SampleBox({0.4, 0.1, 0.1}, o), {0.1f, 0, 0});
    add(testing::SampleBox({0.1, 0.3, 0.1}, o), {0.4f, 0.1f, 0});
    plane_ = RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), 0.02);
    for (int side = 0; side < 2; ++side)
      for (std::size_t i = 0; i < half.size(); ++i) {
        const Eigen::Vector3d p = half.positions[i].cast<double>() + Eigen::Vector3d(0.02, 0, 0);
        const Eigen::Vector3d n = half.normals[i].cast<double>();
        cloud_.positions.push_back((side ? plane_.Apply(p) : p).cast<float>());
        cloud_.normals.push_back((side ? plane_.ApplyToVector(n) : n).cast<float>());
        detection_.point_symmetry.push_back(0);
        detection_.point_instance.push_back(side);
      }
    // The found map: the reflection, turned 1.2 degrees about the y axis, slid 3 cm along z.
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(1.2 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    off_ = *RigidTransform::FromLinearTranslation(turn * plane_.linear(), turn * plane_.translation() + Eigen::Vector3d(0, 0, 0.03));
    DetectedSymmetry s;
    s.instances = {RigidTransform(), off_};
    for (std::size_t p = 0; p < cloud_.size(); ++p)
      if (detection_.point_instance[p] == 0) s.urshape_points.push_back(static_cast<std::uint32_t>(p));
    detection_.symmetries.push_back(s);
    GlobalReflection g;
    g.normal = -Eigen::Vector3d::UnitX();  // either orientation of the normal
    g.offset = -0.02;
    g.support = 0.9;
    planes_.planes.push_back(g);
  }
  PointCloud cloud_;
  SymmetryDetection detection_;
  GlobalReflectionResult planes_;
  RigidTransform plane_, off_;
};

TEST_F(SnapReflectionsTest, AnOffMapTakesThePlanesReflection) {
  auto n = SnapToGlobalReflections(cloud_, kSpacing, 0, planes_, {}, detection_);
  ASSERT_TRUE(n.ok()) << n.status().ToString();
  EXPECT_EQ(*n, 1u);
  const RigidTransform& t = detection_.symmetries[0].instances[1];
  EXPECT_TRUE(t.is_reflection());
  EXPECT_LT((t.linear() - plane_.linear()).norm(), 1e-9);
  EXPECT_LT((t.translation() - plane_.translation()).norm(), 1e-9);
}

TEST_F(SnapReflectionsTest, FarPlanesAxialFamiliesAndRotationsAreLeftAlone) {
  GlobalReflectionResult far = planes_;
  far.planes[0].normal = Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d::UnitZ()) * Eigen::Vector3d::UnitX();
  far.planes[0].offset = 0.02;
  auto n = SnapToGlobalReflections(cloud_, kSpacing, 0, far, {}, detection_);
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 0u);
  GlobalReflectionResult axial = planes_;
  axial.planes[0].axial = true;
  EXPECT_EQ(*SnapToGlobalReflections(cloud_, kSpacing, 0, axial, {}, detection_), 0u);
  EXPECT_EQ(*SnapToGlobalReflections(cloud_, kSpacing, 0, planes_, {.enabled = false}, detection_), 0u);
  EXPECT_LT((detection_.symmetries[0].instances[1].linear() - off_.linear()).norm(), 1e-12);
  SymmetryDetection turned = detection_;
  turned.symmetries[0].instances[1] = RigidTransform::Translation({0.1, 0, 0});
  EXPECT_EQ(*SnapToGlobalReflections(cloud_, kSpacing, 0, planes_, {}, turned), 0u);
}

TEST_F(SnapReflectionsTest, AGlideThatLandsBetterKeepsItsMap) {
  // Move the mirrored half 0.2 along y: the true map is now the reflection and a slide in the
  // plane. The plane's reflection carries the instance onto the scan's empty space beside the
  // urshape, so the instance keeps its own map.
  const RigidTransform slide = RigidTransform::Translation({0, 0.2, 0});
  for (std::size_t p = 0; p < cloud_.size(); ++p)
    if (detection_.point_instance[p] == 1) cloud_.positions[p] = slide.Apply(cloud_.positions[p].cast<double>()).cast<float>();
  const RigidTransform glide = slide * plane_;
  detection_.symmetries[0].instances[1] = glide;
  auto n = SnapToGlobalReflections(cloud_, kSpacing, 0, planes_, {}, detection_);
  ASSERT_TRUE(n.ok()) << n.status().ToString();
  EXPECT_EQ(*n, 0u);
  EXPECT_LT((detection_.symmetries[0].instances[1].translation() - glide.translation()).norm(), 1e-12);
}

TEST_F(SnapReflectionsTest, BadInputsAreRefusedByName) {
  auto r = SnapToGlobalReflections(cloud_, kSpacing, 0, planes_, {.max_angle_deg = 0}, detection_);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("max_angle_deg"), std::string::npos);
  EXPECT_EQ(SnapToGlobalReflections(cloud_, 0, 0, planes_, {}, detection_).status().code(), StatusCode::kInvalidArgument);
  SymmetryDetection short_labels = detection_;
  short_labels.point_symmetry.resize(3);
  EXPECT_EQ(SnapToGlobalReflections(cloud_, kSpacing, 0, planes_, {}, short_labels).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
