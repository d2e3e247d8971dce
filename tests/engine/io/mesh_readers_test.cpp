#include "engine/io/mesh_readers.h"

#include <gtest/gtest.h>

#include "tests/support/test_files.h"

namespace symscan {
namespace {

using testing::Append;

TEST(MeshReadersTest, ObjWithSlashesNegativeIndicesAndQuads) {
  auto r = ReadObj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\nf -4 -2 -1\n", "q.obj");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->mesh);
  EXPECT_EQ(r->mesh->faces.size(), 3u);
  EXPECT_EQ(r->mesh->faces[2], (std::array<std::uint32_t, 3>{0, 2, 3}));
  EXPECT_EQ(ReadObj("v 0 0 0\nf 1 2 3\n", "bad.obj").status().code(), StatusCode::kInvalidArgument);
}

TEST(MeshReadersTest, OffWithComments) {
  auto r = ReadOff("OFF\n# a tetrahedron\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n", "t.off");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->mesh->faces.size(), 4u);
  EXPECT_EQ(r->mesh->vertices.size(), 4u);
  EXPECT_EQ(ReadOff("OFF\n4 4 6\n0 0 0\n1 0 0\n", "trunc.off").status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(ReadOff("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "idx.off").status().code(), StatusCode::kInvalidArgument);
}

TEST(MeshReadersTest, StlBinaryAndAsciiAreWelded) {
  std::string bin(80, ' ');
  Append(bin, static_cast<std::uint32_t>(2));
  const float tris[2][9] = {{0, 0, 0, 1, 0, 0, 0, 1, 0}, {1, 0, 0, 1, 1, 0, 0, 1, 0}};
  for (const auto& t : tris) {
    for (int i = 0; i < 3; ++i) Append(bin, 0.0f);
    for (float v : t) Append(bin, v);
    Append(bin, static_cast<std::uint16_t>(0));
  }
  auto b = ReadStl(bin, "b.stl");
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_EQ(b->format, "stl/binary");
  EXPECT_EQ(b->mesh->vertices.size(), 4u);  // 6 corners welded to 4
  EXPECT_EQ(ReadStl(bin.substr(0, bin.size() - 10), "t.stl").status().code(), StatusCode::kDataLoss);
  const std::string ascii =
      "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid x\n";
  auto a = ReadStl(ascii, "a.stl");
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_EQ(a->mesh->faces.size(), 1u);
}

}  // namespace
}  // namespace symscan
