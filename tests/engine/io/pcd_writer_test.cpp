#include "engine/io/pcd_writer.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "engine/io/read_scan.h"
#include "tests/support/synthetic_shapes.h"
#include "tests/support/test_files.h"

namespace symscan {
namespace {

// The header lines of a PCD file (up to and including DATA) and the byte offset of its body.
std::pair<std::vector<std::string>, std::size_t> Header(const std::string& pcd) {
  std::vector<std::string> lines;
  std::size_t at = 0;
  while (at < pcd.size()) {
    const std::size_t end = pcd.find('\n', at);
    if (end == std::string::npos) break;
    lines.push_back(pcd.substr(at, end - at));
    at = end + 1;
    if (lines.back().rfind("DATA", 0) == 0) break;
  }
  return {lines, at};
}

TEST(PcdWriterTest, BinaryRoundTripWithViewpoint) {
  testing::TempDir dir;
  PointCloud c = testing::SampleCylinder(0.5, 1.0, true, {.spacing = 0.1});
  c.intensity.assign(c.size(), 3.0f);
  c.colors.assign(c.size(), {255, 128, 1});
  c.scanner_position = Eigen::Vector3d(1, 2, 3);
  ASSERT_TRUE(WritePcd(dir.File("c.pcd"), c).ok());
  auto r = ReadScan(dir.File("c.pcd"));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->format, "pcd/binary");
  ASSERT_EQ(r->cloud.size(), c.size());
  EXPECT_EQ(r->cloud.positions[7], c.positions[7]);
  EXPECT_TRUE(r->cloud.normals[7].isApprox(c.normals[7]));
  EXPECT_EQ(r->cloud.colors[2], (std::array<std::uint8_t, 3>{255, 128, 1}));
  ASSERT_TRUE(r->cloud.scanner_position.has_value());
  EXPECT_TRUE(r->cloud.scanner_position->isApprox(Eigen::Vector3d(1, 2, 3)));
}

TEST(PcdWriterTest, PositionsOnlyHeaderAndExactBits) {
  testing::TempDir dir;
  PointCloud c;
  c.origin = Eigen::Vector3d(500000.125, 5400000.5, -12.25);
  c.positions = {{0.1f, -0.2f, 0.3f}, {1e-7f, 123.456f, -0.0f}, {-5, 6, 7}};
  ASSERT_TRUE(WritePcd(dir.File("p.pcd"), c).ok());
  const std::string pcd = testing::ReadFile(dir.File("p.pcd"));
  const auto [lines, body] = Header(pcd);
  EXPECT_EQ(lines, (std::vector<std::string>{"# .PCD v0.7 - written by symscan; origin 500000.125 5400000.5 -12.25",
                                             "VERSION 0.7", "FIELDS x y z", "SIZE 4 4 4", "TYPE F F F", "COUNT 1 1 1",
                                             "WIDTH 3", "HEIGHT 1", "VIEWPOINT 0 0 0 1 0 0 0", "POINTS 3", "DATA binary"}));
  ASSERT_EQ(pcd.size(), body + 3 * 12);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(std::memcmp(pcd.data() + body + 12 * i, c.positions[i].data(), 12), 0) << i;
  auto r = ReadScan(dir.File("p.pcd"));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->cloud.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(r->cloud.positions[i], c.positions[i]);
  EXPECT_FALSE(r->cloud.has_normals());
  EXPECT_FALSE(r->cloud.has_intensity());
  EXPECT_FALSE(r->cloud.has_colors());
}

TEST(PcdWriterTest, AllFieldsInOrderWithPackedRgb) {
  testing::TempDir dir;
  PointCloud c;
  c.positions = {{1, 2, 3}, {4, 5, 6}};
  c.normals = {{0, 0, 1}, {1, 0, 0}};
  c.intensity = {0.5f, 2.0f};
  c.colors = {{0x12, 0x34, 0x56}, {0xff, 0x00, 0x80}};
  ASSERT_TRUE(WritePcd(dir.File("a.pcd"), c).ok());
  const std::string pcd = testing::ReadFile(dir.File("a.pcd"));
  const auto [lines, body] = Header(pcd);
  ASSERT_GE(lines.size(), 6u);
  EXPECT_EQ(lines[2], "FIELDS x y z normal_x normal_y normal_z intensity rgb");
  EXPECT_EQ(lines[3], "SIZE 4 4 4 4 4 4 4 4");
  EXPECT_EQ(lines[4], "TYPE F F F F F F F U");
  EXPECT_EQ(lines[5], "COUNT 1 1 1 1 1 1 1 1");
  ASSERT_EQ(pcd.size(), body + 2 * 32);
  float f[7];
  std::uint32_t rgb = 0;
  std::memcpy(f, pcd.data() + body + 32, 28);
  std::memcpy(&rgb, pcd.data() + body + 32 + 28, 4);
  EXPECT_EQ(Eigen::Vector3f(f[0], f[1], f[2]), Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(Eigen::Vector3f(f[3], f[4], f[5]), Eigen::Vector3f(1, 0, 0));
  EXPECT_EQ(f[6], 2.0f);
  EXPECT_EQ(rgb, 0xff0080u);
  auto r = ReadScan(dir.File("a.pcd"));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->cloud.colors[0], (std::array<std::uint8_t, 3>{0x12, 0x34, 0x56}));
  EXPECT_EQ(r->cloud.intensity[1], 2.0f);
  EXPECT_EQ(r->cloud.normals[1], Eigen::Vector3f(1, 0, 0));
}

TEST(PcdWriterTest, MisalignedAttributesAreLeftOut) {
  testing::TempDir dir;
  PointCloud c;
  c.positions = {{1, 2, 3}, {4, 5, 6}};
  c.normals = {{0, 0, 1}};  // one entry for two points: not an attribute of the cloud
  ASSERT_TRUE(WritePcd(dir.File("m.pcd"), c).ok());
  const std::string pcd = testing::ReadFile(dir.File("m.pcd"));
  EXPECT_NE(pcd.find("\nFIELDS x y z\n"), std::string::npos);
  EXPECT_EQ(pcd.size(), Header(pcd).second + 2 * 12);
}

TEST(PcdWriterTest, AnEmptyCloudReadsBackEmpty) {
  testing::TempDir dir;
  ASSERT_TRUE(WritePcd(dir.File("e.pcd"), PointCloud{}).ok());
  const std::string pcd = testing::ReadFile(dir.File("e.pcd"));
  EXPECT_NE(pcd.find("\nPOINTS 0\n"), std::string::npos);
  EXPECT_EQ(pcd.size(), Header(pcd).second);
  auto r = ReadScan(dir.File("e.pcd"));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->cloud.empty());
}

TEST(PcdWriterTest, AnUnwritablePathFailsNamingTheWriter) {
  testing::TempDir dir;
  PointCloud c;
  c.positions = {{1, 2, 3}};
  const std::string path = dir.File("missing/c.pcd");
  const Status s = WritePcd(path, c);
  EXPECT_EQ(s.code(), StatusCode::kInternal);
  EXPECT_NE(s.message().find("WritePcd: cannot create " + path + ".tmp"), std::string::npos) << s.message();
  EXPECT_FALSE(std::filesystem::exists(dir.File("missing")));
}

}  // namespace
}  // namespace symscan
