#include "engine/io/ply_reader.h"

#include <gtest/gtest.h>

#include <cstring>

namespace symscan {
namespace {

TEST(PlyTest, AsciiWithDoublesKeepsGeoreferencedPrecision) {
  const std::string ply =
      "ply\nformat ascii 1.0\ncomment georeferenced\nelement vertex 3\nproperty double x\nproperty double y\n"
      "property double z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n"
      "500000.013 5400000.021 100.5 0 0 1\n500000.014 5400000.022 100.5 0 0 2\n500001.000 5400001.000 101 1 0 0\n";
  auto r = ReadPly(ply, "geo.ply");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->cloud.origin, Eigen::Vector3d(500000, 5400000, 101));  // rounded first point
  EXPECT_NEAR(r->cloud.positions[0].x(), 0.013f, 1e-6);
  EXPECT_NEAR(r->cloud.positions[1].x() - r->cloud.positions[0].x(), 0.001f, 1e-6);  // mm survives
  EXPECT_NEAR(r->cloud.normals[1].z(), 1.0f, 1e-6);  // normalised
}

TEST(PlyTest, BigEndianAndMeshFaces) {
  std::string ply = "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  auto be_float = [&](float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    for (int i = 3; i >= 0; --i) ply.push_back(static_cast<char>((u >> (8 * i)) & 0xff));
  };
  const float v[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (const auto& p : v)
    for (float c : p) be_float(c);
  ply.push_back(4);
  for (int i : {0, 1, 2, 3})
    for (int b = 3; b >= 0; --b) ply.push_back(static_cast<char>((i >> (8 * b)) & 0xff));
  auto r = ReadPly(ply, "quad.ply");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->mesh.has_value());
  EXPECT_EQ(r->mesh->faces.size(), 2u);  // quad fan-triangulated
  EXPECT_EQ(r->cloud.positions[2], Eigen::Vector3f(1, 1, 0));
}

TEST(PlyTest, NonFinitePolicy) {
  const std::string ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
                          "0 0 0\nnan 1 1\n2 inf 2\n";
  auto dropped = ReadPly(ply, "nan.ply");
  ASSERT_TRUE(dropped.ok());
  EXPECT_EQ(dropped->cloud.size(), 1u);
  EXPECT_EQ(dropped->dropped_non_finite, 2u);
  ReadOptions reject;
  reject.non_finite = NonFinitePolicy::kReject;
  auto r = ReadPly(ply, "nan.ply", reject);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("record 1"), std::string::npos) << r.status().message();
}

}  // namespace
}  // namespace symscan
