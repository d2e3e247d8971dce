#include "tests/eval/triangle_bvh.h"

#include <random>

#include <gtest/gtest.h>

#include "tests/eval/labelled_mesh.h"

namespace symscan::eval {
namespace {

TEST(TriangleBvhTest, RayHitsTheNearestFaceOfManyBoxes) {
  LabelledMesh m;
  for (int k = 0; k < 50; ++k) m.AddBox({k * 2.0, 0, 0}, {k * 2.0 + 1, 1, 1}, RigidTransform(), k);
  const TriangleBvh bvh(m.mesh);
  for (int k = 0; k < 50; ++k) {
    const auto hit = bvh.Intersect({k * 2.0 + 0.5, 0.5, 10}, {0, 0, -1});
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->t, 9.0, 1e-6);
    EXPECT_EQ(m.face_element[hit->face], k);
  }
  // Along x through all boxes: the first one.
  const auto hit = bvh.Intersect({-5, 0.5, 0.5}, {1, 0, 0});
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->t, 5.0, 1e-6);
  EXPECT_EQ(m.face_element[hit->face], 0);
  EXPECT_FALSE(bvh.Intersect({1.5, 0.5, 10}, {0, 0, -1}).has_value());  // the gap between boxes
}

TEST(TriangleBvhTest, ClosestPointMatchesBruteForce) {
  LabelledMesh m;
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int k = 0; k < 40; ++k) {
    const Eigen::Vector3d lo(u(gen), u(gen), u(gen));
    m.AddBox(lo, lo + Eigen::Vector3d(0.3, 0.2, 0.5), RigidTransform(), k);
  }
  const TriangleBvh bvh(m.mesh);
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3d p(u(gen), u(gen), u(gen));
    const auto c = bvh.Closest(p, 100);
    ASSERT_TRUE(c.has_value());
    // Brute force: dense samples of every triangle (an upper bound, within the sampling's step).
    double best = 1e30;
    for (std::size_t f = 0; f < m.mesh.faces.size(); ++f) {
      const Eigen::Vector3d a = m.mesh.vertices[m.mesh.faces[f][0]].cast<double>();
      const Eigen::Vector3d b = m.mesh.vertices[m.mesh.faces[f][1]].cast<double>();
      const Eigen::Vector3d cc = m.mesh.vertices[m.mesh.faces[f][2]].cast<double>();
      for (int i = 0; i <= 20; ++i) {
        for (int j = 0; i + j <= 20; ++j) {
          const Eigen::Vector3d s = a + (b - a) * (i / 20.0) + (cc - a) * (j / 20.0);
          best = std::min(best, (s - p).norm());
        }
      }
    }
    EXPECT_LE(c->distance, best + 1e-9);
    EXPECT_GE(c->distance, best - 0.03);  // the sampling's resolution
    EXPECT_NEAR((c->point - p).norm(), c->distance, 1e-9);
  }
  EXPECT_FALSE(bvh.Closest({100, 100, 100}, 1.0).has_value());
}

}  // namespace
}  // namespace symscan::eval
