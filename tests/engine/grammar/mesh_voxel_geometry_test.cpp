#include "engine/grammar/mesh_voxel_geometry.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/eval/labelled_mesh.h"

namespace symscan {
namespace {

using eval::LabelledMesh;

TriangleMesh UnitBox() {
  LabelledMesh m;
  m.AddBox(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), RigidTransform(), -1);
  return m.mesh;
}

// The square [0,1]^2 at z = 0 cut into n x n cells of two triangles each.
TriangleMesh GridSquare(int n, bool split_vertices) {
  TriangleMesh mesh;
  auto vertex = [&](int i, int j) {
    mesh.vertices.emplace_back(static_cast<float>(i) / n, static_cast<float>(j) / n, 0.0f);
    return static_cast<std::uint32_t>(mesh.vertices.size() - 1);
  };
  std::vector<std::uint32_t> shared;
  if (!split_vertices)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) shared.push_back(vertex(i, j));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      auto at = [&](int a, int b) { return split_vertices ? vertex(a, b) : shared[b * (n + 1) + a]; };
      mesh.faces.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      mesh.faces.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return mesh;
}

TEST(MeshVoxelGeometryTest, BoxHasTwelveFeatureLinesAndLocalPlanes) {
  auto g = MeshVoxelGeometry::Build(UnitBox(), {.voxel_size = 0.05});
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  // The 12 box edges; the faces' diagonals are not features.
  EXPECT_EQ(g->stats().feature_edges, 12u);
  EXPECT_EQ(g->stats().triangles, 12u);
  // Surface area 6 over 0.05^2 = 2400 voxel areas; voxels straddling a face add a few.
  EXPECT_GE(g->size(), 2400u);
  EXPECT_LE(g->size(), 3600u);
  const LocalGeometry face = g->Around(Eigen::Vector3d(0.5, 0.5, 1.0), 0.04);
  EXPECT_EQ(face.planes.size(), 1u);
  EXPECT_EQ(face.lines.size(), 0u);  // the face's diagonal is not a feature
  const LocalGeometry edge = g->Around(Eigen::Vector3d(0.5, 0.0, 1.0), 0.04);
  EXPECT_EQ(edge.planes.size(), 2u);
  EXPECT_EQ(edge.lines.size(), 1u);
  const LocalGeometry corner = g->Around(Eigen::Vector3d(1, 1, 1), 0.04);
  EXPECT_EQ(corner.planes.size(), 3u);
  EXPECT_EQ(corner.lines.size(), 3u);
  EXPECT_TRUE(g->Around(Eigen::Vector3d(0.5, 0.5, 0.5), 0.2).empty());
}

TEST(MeshVoxelGeometryTest, LocalGeometryDoesNotDependOnTheTriangulationOrSplitVertices) {
  for (const auto& [n, split] : std::vector<std::pair<int, bool>>{{1, false}, {7, false}, {7, true}}) {
    auto g = MeshVoxelGeometry::Build(GridSquare(n, split), {.voxel_size = 0.05});
    ASSERT_TRUE(g.ok()) << g.status().ToString();
    const LocalGeometry mid = g->Around(Eigen::Vector3d(0.51, 0.47, 0), 0.1);
    EXPECT_EQ(mid.planes.size(), 1u) << n << " " << split;
    EXPECT_EQ(mid.lines.size(), 0u) << n << " " << split;
    const LocalGeometry border = g->Around(Eigen::Vector3d(0.5, 0.0, 0), 0.04);
    EXPECT_EQ(border.lines.size(), 1u) << n << " " << split;
  }
}

TEST(MeshVoxelGeometryTest, CoversComparesUnderARigidMotion) {
  auto g = MeshVoxelGeometry::Build(UnitBox(), {.voxel_size = 0.05});
  ASSERT_TRUE(g.ok());
  const LocalGeometry a = g->Around(Eigen::Vector3d(0.2, 0.0, 1.0), 0.04);  // on the edge y = 0, z = 1
  const LocalGeometry b = g->Around(Eigen::Vector3d(0.7, 0.0, 1.0), 0.04);
  const LocalGeometry c = g->Around(Eigen::Vector3d(0.2, 0.3, 1.0), 0.04);  // on the top face only
  const RigidTransform shift = RigidTransform::Translation(Eigen::Vector3d(0.5, 0, 0));
  EXPECT_TRUE(g->Covers(a, shift, b));
  EXPECT_TRUE(g->Covers(b, shift.Inverse(), a));
  EXPECT_FALSE(g->Covers(a, RigidTransform::Translation(Eigen::Vector3d(0, 0.3, 0)), c));  // the edge has no partner
  EXPECT_TRUE(g->Covers(c, RigidTransform::Translation(Eigen::Vector3d(0, -0.3, 0)), a));  // the plane has one
  // A shift by a tenth of the offset tolerance still matches; by ten tolerances it does not.
  const double tol = g->offset_tolerance();
  EXPECT_TRUE(g->Covers(a, RigidTransform::Translation(Eigen::Vector3d(0.5, 0.1 * tol, 0)), b));
  EXPECT_FALSE(g->Covers(a, RigidTransform::Translation(Eigen::Vector3d(0.5, 10 * tol, 0)), b));
}

TEST(MeshVoxelGeometryTest, DegenerateTrianglesAreLeftOut) {
  TriangleMesh mesh = GridSquare(1, false);
  mesh.vertices.emplace_back(2.0f, 0.0f, 0.0f);
  mesh.vertices.emplace_back(3.0f, 0.0f, 0.0f);
  mesh.vertices.emplace_back(4.0f, 1e-7f, 0.0f);
  mesh.faces.push_back({4, 5, 6});  // a sliver: altitude 1e-7 over an edge of 2
  mesh.faces.push_back({4, 4, 5});  // zero area
  auto g = MeshVoxelGeometry::Build(mesh, {.voxel_size = 0.05});
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->stats().triangles, 2u);
  EXPECT_EQ(g->stats().degenerate, 2u);
  EXPECT_EQ(g->stats().feature_edges, 4u);
  EXPECT_LE(g->bbox_max().x(), 1.0);
}

TEST(MeshVoxelGeometryTest, BadInputIsRefusedByName) {
  EXPECT_EQ(MeshVoxelGeometry::Build(UnitBox(), {.voxel_size = 0}).status().code(), StatusCode::kInvalidArgument);
  TriangleMesh nan = UnitBox();
  nan.vertices[3].x() = std::nanf("");
  auto bad = MeshVoxelGeometry::Build(nan, {.voxel_size = 0.05});
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("vertex 3"), std::string::npos) << bad.status().message();
  TriangleMesh out_of_range = UnitBox();
  out_of_range.faces[0][1] = 999;
  EXPECT_EQ(MeshVoxelGeometry::Build(out_of_range, {.voxel_size = 0.05}).status().code(),
            StatusCode::kInvalidArgument);
  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.faces = {{0, 1, 2}};
  EXPECT_EQ(MeshVoxelGeometry::Build(flat, {.voxel_size = 0.05}).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(MeshVoxelGeometry::Build(TriangleMesh{}, {.voxel_size = 0.05}).status().code(),
            StatusCode::kFailedPrecondition);
  auto big = MeshVoxelGeometry::Build(UnitBox(), {.voxel_size = 1e-4, .max_voxels = 1000});
  EXPECT_EQ(big.status().code(), StatusCode::kResourceExhausted);
  EXPECT_NE(big.status().message().find("max_voxels"), std::string::npos);
}

TEST(MeshVoxelGeometryTest, AMeshBeyondTheIndexRangeIsRefused) {
  TriangleMesh far = UnitBox();
  for (auto& v : far.vertices) v.x() += 9000.0f;  // 9000 units from the origin, voxels of 1e-5
  auto g = MeshVoxelGeometry::Build(far, {.voxel_size = 1e-5});
  EXPECT_EQ(g.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(g.status().message().find("index range"), std::string::npos) << g.status().message();
}

TEST(MeshVoxelGeometryTest, StoppedBuildIsCancelled) {
  Progress progress;
  progress.RequestStop();
  EXPECT_EQ(MeshVoxelGeometry::Build(UnitBox(), {.voxel_size = 0.05}, progress).status().code(),
            StatusCode::kCancelled);
}

TEST(MeshVoxelGeometryTest, DefaultRadiusIsOnePointSixPercentOfTheLongestSide) {
  LabelledMesh m;
  m.AddBox(Eigen::Vector3d::Zero(), Eigen::Vector3d(2, 1, 0.5), RigidTransform(), -1);
  EXPECT_NEAR(DefaultSimilarityRadius(m.mesh), 0.032, 1e-6);
  EXPECT_EQ(DefaultSimilarityRadius(TriangleMesh{}), 0);
}

}  // namespace
}  // namespace symscan
