#include "engine/analysis/mesh_feature_lines.h"

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

TEST(MeshFeatureLinesTest, BoxMeshGivesTwelveCreaseRunsIndependentOfTriangulation) {
  const TriangleMesh box = testing::BoxMesh({1, 2, 3});
  auto r = ExtractMeshFeatureLines(box, {.spacing = 0.1, .intersections = false});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->crease_edges, 12u);  // face diagonals are flat, not creases
  EXPECT_EQ(r->border_edges, 0u);
  EXPECT_EQ(r->runs, 12u);
  EXPECT_EQ(r->samples.size(), 4u * (10 + 20 + 30));
  for (const LineSample& s : r->samples) {
    EXPECT_GT(s.surface_curvature, 0.0f);  // convex creases
    EXPECT_NEAR(s.tangent.cwiseAbs().maxCoeff(), 1.0f, 1e-5f);
  }
  // Split every face into 4 triangles: the same 12 runs and samples.
  TriangleMesh fine = box;
  fine.faces.clear();
  for (const auto& t : box.faces) {
    const auto c = static_cast<std::uint32_t>(fine.vertices.size());
    fine.vertices.push_back((box.vertices[t[0]] + box.vertices[t[1]] + box.vertices[t[2]]) / 3.0f);
    fine.faces.push_back({t[0], t[1], c});
    fine.faces.push_back({t[1], t[2], c});
    fine.faces.push_back({t[2], t[0], c});
  }
  auto rf = ExtractMeshFeatureLines(fine, {.spacing = 0.1, .intersections = false});
  ASSERT_TRUE(rf.ok());
  EXPECT_EQ(rf->runs, 12u);
  EXPECT_EQ(rf->samples.size(), r->samples.size());
}

TEST(MeshFeatureLinesTest, BordersAndIntersections) {
  // Two unit squares crossing each other at right angles (x-z and y-z planes through the centre).
  TriangleMesh m;
  const float v[8][3] = {{-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}, {0, -1, -1}, {0, 1, -1}, {0, 1, 1}, {0, -1, 1}};
  for (const auto& p : v) m.vertices.emplace_back(p[0], p[1], p[2]);
  m.faces = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}};
  auto r = ExtractMeshFeatureLines(m, {.spacing = 0.1});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->border_edges, 8u);
  EXPECT_GT(r->intersection_segments, 0u);
  int on_axis = 0;  // the intersection is the z axis
  for (const LineSample& s : r->samples)
    if (std::hypot(s.position.x(), s.position.y()) < 1e-4 && std::fabs(s.tangent.z()) > 0.999f) ++on_axis;
  EXPECT_GE(on_axis, 19);
  EXPECT_EQ(ExtractMeshFeatureLines(m, {.spacing = 0}).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
