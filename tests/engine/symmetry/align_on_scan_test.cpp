// AlignOnScan on a box standing on a plate: a placement 2 cm and 1 degree off returns to the
// identity; a placement far from any geometry is refused; samples favour the box's edges.
#include "engine/symmetry/align_on_scan.h"

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

class AlignOnScanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const testing::SampleOptions o{.spacing = 0.01};
    PointCloud plate = testing::SamplePlane(1.0, 1.0, o);  // z = 0, centred, normals +z
    PointCloud box = testing::SampleBox({0.3, 0.2, 0.1}, o);
    for (std::size_t i = 0; i < plate.size(); ++i) Add(plate.positions[i] + kShift.cast<float>(), plate.normals[i]);
    for (std::size_t i = 0; i < box.size(); ++i) {
      if (box.normals[i].z() < -0.5f) continue;  // the bottom face lies on the plate
      // The scene is off the 5 cm grid, so that edges run through voxels, not along their faces.
      Add(box.positions[i] - Eigen::Vector3f(0.15f, 0.1f, 0.f) + kShift.cast<float>(), box.normals[i]);
    }
    tree_ = std::make_unique<KdTree>(cloud_.positions);
    for (std::uint32_t i = 0; i < cloud_.size(); ++i) {
      const Eigen::Vector3f& p = cloud_.positions[i];
      if (std::fabs(p.x()) < 0.3f && std::fabs(p.y()) < 0.25f) urshape_.push_back(i);  // the box and a margin
    }
  }
  void Add(const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
    cloud_.positions.push_back(p);
    cloud_.normals.push_back(n);
  }
  const Eigen::Vector3d kShift{0.013, 0.021, 0.017};
  PointCloud cloud_;
  std::unique_ptr<KdTree> tree_;
  std::vector<std::uint32_t> urshape_;
};

TEST_F(AlignOnScanTest, AnOffPlacementReturnsToTheScan) {
  const auto samples = AlignmentSamples(cloud_, urshape_, 0.05, 256);
  ASSERT_GE(samples.size(), 50u);
  const RigidTransform off = RigidTransform::Translation({0.02, -0.015, 0.005}) *
                             RigidTransform::Orthonormalized(Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                                                             Eigen::Vector3d::Zero());
  auto r = AlignOnScan(cloud_, *tree_, samples, off, {.iterations = 10, .reach = 0.05});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->has_value());
  const Eigen::Vector3d corner = Eigen::Vector3d(0.15, 0.1, 0.1) + kShift;
  EXPECT_LT(((*r)->Apply(corner) - corner).norm(), 0.002);
  EXPECT_LT((*r)->RotationAngleTo(RigidTransform()), 0.1 * M_PI / 180.0);
  // One iteration gets only part of the way.
  auto one = AlignOnScan(cloud_, *tree_, samples, off, {.iterations = 1, .reach = 0.05});
  ASSERT_TRUE(one.ok() && one->has_value());
  EXPECT_LT(((*one)->Apply(corner) - corner).norm(), (off.Apply(corner) - corner).norm());
}

TEST_F(AlignOnScanTest, NothingNearIsNoAlignmentAndBadInputsAreClear) {
  const auto samples = AlignmentSamples(cloud_, urshape_, 0.05, 256);
  auto far = AlignOnScan(cloud_, *tree_, samples, RigidTransform::Translation({0, 0, 1}), {.reach = 0.05});
  ASSERT_TRUE(far.ok());
  EXPECT_FALSE(far->has_value());
  EXPECT_EQ(AlignOnScan(cloud_, *tree_, samples, RigidTransform(), {.reach = 0}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(AlignOnScan(cloud_, *tree_, samples, RigidTransform(), {.iterations = 0, .reach = 0.05}).status().code(),
            StatusCode::kInvalidArgument);
  PointCloud bare;
  bare.positions = cloud_.positions;
  EXPECT_EQ(AlignOnScan(bare, *tree_, samples, RigidTransform(), {.reach = 0.05}).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_TRUE(AlignmentSamples(bare, urshape_, 0.05, 256).empty());
}

// Edges first: with a cap below the number of non-flat voxels, every sample lies on the box's
// edges (within a voxel of two faces), none on the plate's open area.
TEST_F(AlignOnScanTest, SamplesPreferEdgesAndAreDeterministic) {
  const auto all = AlignmentSamples(cloud_, urshape_, 0.05, 100000);
  const auto few = AlignmentSamples(cloud_, urshape_, 0.05, 20);
  ASSERT_EQ(few.size(), 20u);
  EXPECT_GT(all.size(), few.size());
  for (const ScanSample& s : few) {
    const Eigen::Vector3d p = s.position - kShift;
    const bool near_x = std::fabs(std::fabs(p.x()) - 0.15) < 0.05, near_y = std::fabs(std::fabs(p.y()) - 0.1) < 0.05;
    const bool near_z = std::fabs(p.z() - 0.1) < 0.05 || p.z() < 0.05;
    EXPECT_GE(int(near_x) + int(near_y) + int(near_z), 2) << p.transpose();
  }
  const auto again = AlignmentSamples(cloud_, urshape_, 0.05, 20);
  for (std::size_t i = 0; i < few.size(); ++i) EXPECT_EQ(few[i].position, again[i].position);
}

}  // namespace
}  // namespace symscan
