#include "engine/core/point_cloud.h"

#include <gtest/gtest.h>

#include <cmath>

namespace symscan {
namespace {

TEST(PointCloudTest, BoundsAreTheComponentwiseMinimumAndMaximum) {
  const std::vector<Eigen::Vector3f> points = {{1, -2, 3}, {-4, 5, 0.5f}, {2, 0, -6}};
  const Bounds b = ComputeBounds(points);
  EXPECT_EQ(b.min, Eigen::Vector3f(-4, -2, -6));
  EXPECT_EQ(b.max, Eigen::Vector3f(2, 5, 3));
  EXPECT_EQ(b.extent(), Eigen::Vector3f(6, 7, 9));
  EXPECT_FLOAT_EQ(b.diagonal(), std::sqrt(36.0f + 49.0f + 81.0f));
}

TEST(PointCloudTest, OnePointHasZeroExtent) {
  const Bounds b = ComputeBounds({{0.25f, -1, 7}});
  EXPECT_EQ(b.min, b.max);
  EXPECT_EQ(b.extent(), Eigen::Vector3f::Zero());
  EXPECT_EQ(b.diagonal(), 0.0f);
}

TEST(PointCloudTest, EmptyBoundsAreInvertedButHaveZeroExtent) {
  const Bounds b = ComputeBounds({});
  EXPECT_GT(b.min.x(), b.max.x());
  EXPECT_GT(b.min.y(), b.max.y());
  EXPECT_GT(b.min.z(), b.max.z());
  EXPECT_EQ(b.extent(), Eigen::Vector3f::Zero());  // clamped, never negative
  EXPECT_EQ(b.diagonal(), 0.0f);
}

TEST(PointCloudTest, AnAttributeCountsOnlyWithOneEntryPerPoint) {
  PointCloud c;
  EXPECT_TRUE(c.empty());
  EXPECT_FALSE(c.has_normals());
  c.positions.assign(3, Eigen::Vector3f::Zero());
  EXPECT_EQ(c.size(), 3u);
  EXPECT_FALSE(c.empty());
  c.normals.assign(2, Eigen::Vector3f::UnitZ());
  c.intensity.assign(4, 1.0f);
  c.colors.assign(1, {1, 2, 3});
  EXPECT_FALSE(c.has_normals());
  EXPECT_FALSE(c.has_intensity());
  EXPECT_FALSE(c.has_colors());
  c.normals.resize(3);
  c.intensity.resize(3);
  c.colors.resize(3);
  EXPECT_TRUE(c.has_normals());
  EXPECT_TRUE(c.has_intensity());
  EXPECT_TRUE(c.has_colors());
}

}  // namespace
}  // namespace symscan
