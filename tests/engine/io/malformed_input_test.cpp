// Every malformed-input case of the engine-foundations issue gets a named error, never a crash.
#include <gtest/gtest.h>

#include "engine/io/ply_writer.h"
#include "engine/io/read_scan.h"
#include "tests/support/synthetic_shapes.h"
#include "tests/support/test_files.h"

namespace symscan {
namespace {

std::string BinaryPly(std::size_t n) {
  testing::TempDir dir;
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) c.positions.emplace_back(static_cast<float>(i), 0.0f, 1.0f);
  EXPECT_TRUE(WritePly(dir.File("p.ply"), c).ok());
  return testing::ReadFile(dir.File("p.ply"));
}

TEST(MalformedInputTest, TruncatedBinaryPly) {
  const std::string ply = BinaryPly(100);
  auto r = ReadScanFromMemory(ply.substr(0, ply.size() - 7), "t.ply");
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(r.status().message().find("t.ply"), std::string::npos);
  auto header_only = ReadScanFromMemory(ply.substr(0, 30), "h.ply");
  EXPECT_EQ(header_only.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(header_only.status().message().find("end_header"), std::string::npos);
}

TEST(MalformedInputTest, LyingHeaderCount) {
  std::string ply = BinaryPly(10);
  const auto pos = ply.find("element vertex 10");
  ply.replace(pos, 17, "element vertex 99999999");
  auto r = ReadScanFromMemory(ply, "lie.ply");
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(r.status().message().find("lying header"), std::string::npos) << r.status().message();
}

TEST(MalformedInputTest, AbsurdSizesAreRefusedBeforeAllocation) {
  std::string ply = BinaryPly(10);
  ply.replace(ply.find("element vertex 10"), 17, "element vertex 18446744073709551615");
  auto r = ReadScanFromMemory(ply, "huge.ply");
  EXPECT_EQ(r.status().code(), StatusCode::kResourceExhausted);
  ReadOptions small;
  small.max_points = 5;
  EXPECT_EQ(ReadScanFromMemory(BinaryPly(10), "ten.ply", small).status().code(), StatusCode::kResourceExhausted);
  const std::string pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 4000000000000\nDATA binary\n";
  EXPECT_EQ(ReadScanFromMemory(pcd, "huge.pcd").status().code(), StatusCode::kResourceExhausted);
}

TEST(MalformedInputTest, EmptyCloudReadsAsZeroPoints) {
  auto r = ReadScanFromMemory(BinaryPly(0), "zero.ply");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->cloud.empty());
}

TEST(MalformedInputTest, AllNaNCloudIsDroppedWithACount) {
  std::string s;
  for (int i = 0; i < 20; ++i) s += "nan nan nan\n";
  auto r = ReadScanFromMemory(s, "nan.xyz");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->cloud.size(), 0u);
  EXPECT_EQ(r->dropped_non_finite, 20u);
}

TEST(MalformedInputTest, BadHeaders) {
  EXPECT_EQ(ReadScanFromMemory("ply\nformat foo 1.0\nend_header\n", "f.ply").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadScanFromMemory("ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nend_header\n1\n", "noxyz.ply").status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadScanFromMemory("ply\nformat ascii 1.0\nelement vertex 1\nproperty quux x\nend_header\n", "t.ply").status().code(),
            StatusCode::kInvalidArgument);
  const std::string pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 1\nDATA ascii\n1 2 3\n";
  auto r = ReadScanFromMemory(pcd, "m.pcd");
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("SIZE has 2 entries but FIELDS has 3"), std::string::npos);
  const std::string trunc = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n0123456789";
  EXPECT_EQ(ReadScanFromMemory(trunc, "t.pcd").status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(ReadScanFromMemory("VERSION 0.7\nFIELDS x y z\n", "nodata.pcd").status().code(), StatusCode::kDataLoss);
}

}  // namespace
}  // namespace symscan
