#include "engine/preprocess/sample_mesh.h"

#include <gtest/gtest.h>

#include "engine/spatial/kd_tree.h"
#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

TEST(SampleMeshTest, UniformSamplesOnTheSurfaceWithFaceNormals) {
  const TriangleMesh box = testing::BoxMesh({1, 2, 3});
  auto s = SampleMesh(box, {.spacing = 0.05, .seed = 3});
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_NEAR(s->surface_area, 22.0, 1e-4);
  // About area / (1.6 r^2) samples.
  EXPECT_NEAR(static_cast<double>(s->cloud.size()), 22.0 / (1.6 * 0.0025), 0.2 * 22.0 / (1.6 * 0.0025));
  for (std::size_t i = 0; i < s->cloud.size(); ++i) {
    const Eigen::Vector3f& p = s->cloud.positions[i];
    const Eigen::Vector3f& n = s->cloud.normals[i];
    // On a face, with that face's outward normal.
    const Eigen::Vector3f size(1, 2, 3);
    int on = 0;
    for (int a = 0; a < 3; ++a) {
      if (std::fabs(p[a]) < 1e-5f && n[a] < -0.999f) ++on;
      if (std::fabs(p[a] - size[a]) < 1e-5f && n[a] > 0.999f) ++on;
    }
    EXPECT_EQ(on, 1) << p.transpose() << " n " << n.transpose();
  }
  // Each sample names the face it lies on: the face's normal is the sample's.
  ASSERT_EQ(s->faces.size(), s->cloud.size());
  for (std::size_t i = 0; i < s->cloud.size(); ++i) {
    ASSERT_LT(s->faces[i], box.faces.size());
    EXPECT_GT(box.FaceNormalScaled(s->faces[i]).normalized().dot(s->cloud.normals[i]), 0.999f) << i;
  }
  KdTree tree(s->cloud.positions);
  std::vector<Neighbor> nb;
  for (std::size_t i = 0; i < s->cloud.size(); i += 11) {
    tree.Knn(s->cloud.positions[i], 2, nb);
    EXPECT_GE(std::sqrt(nb[1].second), 0.05f * 0.999f);
  }
  EXPECT_EQ(SampleMesh(TriangleMesh{}, {}).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(SampleMesh(box, {.spacing = 1e-6}).status().code(), StatusCode::kResourceExhausted);
}

}  // namespace
}  // namespace symscan
