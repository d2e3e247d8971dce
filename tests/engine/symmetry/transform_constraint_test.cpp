// TransformConstraint: slippage of a piece of the scan (thesis 2.2) as a measure of how firmly
// it pins a rigid transform.
#include "engine/symmetry/transform_constraint.h"

#include <numeric>

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

std::vector<std::uint32_t> All(const PointCloud& c) {
  std::vector<std::uint32_t> v(c.size());
  std::iota(v.begin(), v.end(), 0u);
  return v;
}

TEST(TransformConstraintTest, APlaneAndACylinderSlipABoxDoesNot) {
  const PointCloud plane = testing::SamplePlane(1.0, 0.8, {.spacing = 0.01});
  const PointCloud cylinder = testing::SampleCylinder(0.2, 0.5, false, {.spacing = 0.01});
  const PointCloud box = testing::SampleBox({0.4, 0.3, 0.2}, {.spacing = 0.01});
  const double p = TransformConstraint(plane, All(plane), 0.01);
  const double c = TransformConstraint(cylinder, All(cylinder), 0.01);
  const double b = TransformConstraint(box, All(box), 0.01);
  EXPECT_LT(p, 1e-6);
  EXPECT_LT(c, 1e-6);
  EXPECT_GT(b, 0.05);
}

TEST(TransformConstraintTest, CellsEqualiseDensity) {
  // A box whose top is sampled 16x more densely than its sides: by points, the top dominates;
  // by cells of the coarse spacing, each face counts by its area.
  PointCloud box = testing::SampleBox({0.4, 0.3, 0.2}, {.spacing = 0.01});
  const PointCloud top = testing::SamplePlane(0.4, 0.3, {.spacing = 0.0025});
  for (std::size_t i = 0; i < top.size(); ++i) {
    box.positions.push_back(top.positions[i] + Eigen::Vector3f(0.2f, 0.15f, 0.2f));
    box.normals.push_back(top.normals[i]);
  }
  const double by_points = TransformConstraint(box, All(box), 1e-4, 1u << 30);
  const double by_cells = TransformConstraint(box, All(box), 0.01, 1u << 30);
  EXPECT_GT(by_cells, 1.5 * by_points);
}

TEST(TransformConstraintTest, TooFewPointsOrNoNormalsGiveZero) {
  PointCloud box = testing::SampleBox({0.4, 0.3, 0.2}, {.spacing = 0.01});
  EXPECT_EQ(TransformConstraint(box, {0, 1, 2}, 0.01), 0.0);
  box.normals.clear();
  EXPECT_EQ(TransformConstraint(box, All(box), 0.01), 0.0);
}

}  // namespace
}  // namespace symscan
