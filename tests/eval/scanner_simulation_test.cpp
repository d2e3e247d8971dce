#include "tests/eval/scanner_simulation.h"

#include <cmath>

#include <gtest/gtest.h>

namespace symscan::eval {
namespace {

LabelledMesh FloorWithBox() {
  LabelledMesh m;
  m.AddQuad({-5, -5, 0}, {5, -5, 0}, {5, 5, 0}, {-5, 5, 0}, RigidTransform(), -1);
  const int type = m.AddType("box");
  const int e = m.AddElement(type, RigidTransform());
  m.AddBox({-0.5, -0.5, 0}, {0.5, 0.5, 1}, RigidTransform(), e);
  return m;
}

TEST(ScannerSimulationTest, NoiseFreeReturnsLieOnTheSurfaceAndKeepTheirElement) {
  const LabelledMesh m = FloorWithBox();
  const SimulatedScan scan = SimulateScan(m, {.stations = {{3, 0, 1.5}}, .angular_step = 0.01, .dropout = 0});
  ASSERT_GT(scan.cloud.size(), 1000u);
  std::size_t on_box = 0;
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    const Eigen::Vector3f p = scan.cloud.positions[i];
    EXPECT_EQ(p, scan.true_position[i]);
    const bool box = std::abs(p.x()) <= 0.5001f && std::abs(p.y()) <= 0.5001f && p.z() > 1e-4f;
    EXPECT_EQ(scan.element[i] >= 0, box) << p.transpose();
    on_box += box ? 1 : 0;
    // The box occludes the floor behind it (x < -0.5 in its shadow).
    if (scan.element[i] < 0 && std::abs(p.y()) < 0.3f) {
      EXPECT_FALSE(p.x() < -0.6f && p.x() > -1.2f) << p.transpose();
    }
  }
  EXPECT_GT(on_box, 100u);
  // Only the faces the station sees: no return on the far side (x = -0.5).
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    if (scan.element[i] >= 0) {
      EXPECT_GT(scan.cloud.positions[i].x(), -0.499f);
    }
  }
}

TEST(ScannerSimulationTest, DensityFallsWithRangeAndNoiseIsAlongTheRay) {
  const LabelledMesh m = FloorWithBox();
  const ScannerOptions o{.stations = {{0, -4.9, 1.0}}, .angular_step = 0.004, .range_noise = 0.01, .dropout = 0};
  const SimulatedScan scan = SimulateScan(m, o);
  std::size_t near = 0, far = 0;
  double sq = 0;
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    const Eigen::Vector3f d = scan.cloud.positions[i] - scan.true_position[i];
    const Eigen::Vector3f ray = (scan.true_position[i] - o.stations[0].cast<float>()).normalized();
    EXPECT_LT((d - d.dot(ray) * ray).norm(), 1e-4f);
    sq += d.squaredNorm();
    if (scan.element[i] >= 0) continue;
    const float y = scan.true_position[i].y();
    if (std::abs(scan.true_position[i].x()) < 1 && y > -4.5f && y < -3.5f) ++near;
    if (std::abs(scan.true_position[i].x()) < 1 && y > 3.5f && y < 4.5f) ++far;
  }
  EXPECT_GT(near, 10 * far);
  EXPECT_NEAR(std::sqrt(sq / static_cast<double>(scan.cloud.size())), 0.01, 0.002);
}

TEST(ScannerSimulationTest, SameSeedSameScanAndHolesRemoveReturns) {
  const LabelledMesh m = FloorWithBox();
  ScannerOptions o{.stations = {{3, 0, 1.5}, {-3, 1, 2}}, .angular_step = 0.01, .range_noise = 0.005, .seed = 4};
  const SimulatedScan a = SimulateScan(m, o), b = SimulateScan(m, o);
  ASSERT_EQ(a.cloud.size(), b.cloud.size());
  for (std::size_t i = 0; i < a.cloud.size(); ++i) ASSERT_EQ(a.cloud.positions[i], b.cloud.positions[i]);
  o.holes = 5;
  o.hole_radius = 0.5;
  const SimulatedScan c = SimulateScan(m, o);
  EXPECT_LT(c.cloud.size(), a.cloud.size());
  EXPECT_EQ(c.element.size(), c.cloud.size());
}

}  // namespace
}  // namespace symscan::eval
