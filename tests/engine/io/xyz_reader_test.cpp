#include "engine/io/xyz_reader.h"

#include <gtest/gtest.h>

namespace symscan {
namespace {

TEST(XyzTest, ColumnLayouts) {
  auto three = ReadXyz("# comment\n1 2 3\n4,5,6\n", "a.xyz", false);
  ASSERT_TRUE(three.ok()) << three.status().ToString();
  EXPECT_EQ(three->cloud.size(), 2u);
  EXPECT_EQ(three->cloud.positions[1], Eigen::Vector3f(4, 5, 6));
  auto normals = ReadXyz("0 0 0 0 0 2\n1 1 1 1 0 0\n", "n.xyz", false);
  ASSERT_TRUE(normals.ok());
  EXPECT_TRUE(normals->cloud.has_normals());
  EXPECT_EQ(normals->cloud.normals[0], Eigen::Vector3f(0, 0, 1));
  auto pts = ReadXyz("2\n1 2 3 -5 10 20 30\n4 5 6 -7 40 50 60\n", "s.pts", true);
  ASSERT_TRUE(pts.ok()) << pts.status().ToString();
  EXPECT_EQ(pts->declared_points, 2u);
  EXPECT_EQ(pts->cloud.intensity[1], -7.0f);
  EXPECT_EQ(pts->cloud.colors[1], (std::array<std::uint8_t, 3>{40, 50, 60}));
}

TEST(XyzTest, ErrorsNameTheLine) {
  auto bad = ReadXyz("1 2 3\n4 five 6\n", "b.xyz", false);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("line 2"), std::string::npos) << bad.status().message();
  auto ragged = ReadXyz("1 2 3\n4 5 6 7\n", "r.xyz", false);
  EXPECT_EQ(ragged.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadXyz("999999\n1 2 3\n", "big.pts", true).status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(ReadXyz("999999999999\n1 2 3\n", "huge.pts", true).status().code(), StatusCode::kResourceExhausted);
}

}  // namespace
}  // namespace symscan
