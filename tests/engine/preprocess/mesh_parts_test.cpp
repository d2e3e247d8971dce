// WeldVertices and FindMeshParts: split vertices (the same position twice) are welded, so a box
// whose faces carry their own vertices is one piece; two boxes apart are two pieces, numbered by
// their first face; a face with an index out of range belongs to no piece.
#include "engine/preprocess/mesh_parts.h"

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

// `mesh` with every face given vertices of its own (as OBJ exports with per-face normals do).
TriangleMesh SplitVertices(const TriangleMesh& mesh) {
  TriangleMesh out;
  for (const auto& f : mesh.faces) {
    const auto base = static_cast<std::uint32_t>(out.vertices.size());
    for (int k = 0; k < 3; ++k) out.vertices.push_back(mesh.vertices[f[k]]);
    out.faces.push_back({base, base + 1, base + 2});
  }
  return out;
}

void Append(TriangleMesh& to, const TriangleMesh& mesh, const Eigen::Vector3f& shift) {
  const auto base = static_cast<std::uint32_t>(to.vertices.size());
  for (const auto& v : mesh.vertices) to.vertices.push_back(v + shift);
  for (const auto& f : mesh.faces) to.faces.push_back({base + f[0], base + f[1], base + f[2]});
}

TEST(MeshPartsTest, SplitVerticesAreWeldedIntoOnePiece) {
  const TriangleMesh split = SplitVertices(testing::BoxMesh({1, 2, 3}));
  const std::vector<std::uint32_t> weld = WeldVertices(split);
  ASSERT_EQ(weld.size(), split.vertices.size());
  for (std::size_t v = 0; v < weld.size(); ++v) {
    EXPECT_LE(weld[v], v);
    EXPECT_EQ(split.vertices[weld[v]], split.vertices[v]);
  }
  const MeshParts parts = FindMeshParts(split);
  EXPECT_EQ(parts.count, 1u);
  for (std::int32_t p : parts.face_part) EXPECT_EQ(p, 0);
}

TEST(MeshPartsTest, SeparateBoxesAreSeparatePiecesAndBadFacesNone) {
  TriangleMesh two;
  Append(two, SplitVertices(testing::BoxMesh({1, 1, 1})), {0, 0, 0});
  Append(two, testing::BoxMesh({1, 1, 1}), {1.5f, 0, 0});
  const std::size_t first = two.faces.size() / 2;
  two.faces.push_back({0, 1, static_cast<std::uint32_t>(two.vertices.size())});  // out of range
  const MeshParts parts = FindMeshParts(two);
  EXPECT_EQ(parts.count, 2u);
  for (std::size_t f = 0; f < first; ++f) EXPECT_EQ(parts.face_part[f], 0) << f;
  for (std::size_t f = first; f + 1 < two.faces.size(); ++f) EXPECT_EQ(parts.face_part[f], 1) << f;
  EXPECT_EQ(parts.face_part.back(), -1);
  EXPECT_EQ(FindMeshParts(TriangleMesh{}).count, 0u);
}

}  // namespace
}  // namespace symscan
