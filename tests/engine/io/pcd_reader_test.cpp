#include "engine/io/pcd_reader.h"

#include <gtest/gtest.h>

#include "tests/support/test_files.h"

namespace symscan {
namespace {

using testing::Append;

// LZF stream of literal runs only (valid LZF; enough to exercise binary_compressed).
std::string LzfLiterals(const std::string& raw) {
  std::string out;
  for (std::size_t i = 0; i < raw.size(); i += 32) {
    const std::size_t n = std::min<std::size_t>(32, raw.size() - i);
    out.push_back(static_cast<char>(n - 1));
    out.append(raw, i, n);
  }
  return out;
}

TEST(PcdTest, AsciiWithOrganisedNaNs) {
  const std::string pcd = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
                          "WIDTH 2\nHEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n"
                          "1 2 3 4.2108e+06\nnan nan nan 0\n4 5 6 0\n7 8 9 0\n";
  auto r = ReadPcd(pcd, "org.pcd");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->cloud.size(), 3u);
  EXPECT_EQ(r->dropped_non_finite, 1u);
  EXPECT_EQ(r->cloud.positions[1], Eigen::Vector3f(4, 5, 6));
}

TEST(PcdTest, BinaryCompressedIsColumnMajorLzf) {
  const int n = 5;
  std::string raw;  // column-major: all x, then all y, then all z, then intensity
  for (int f = 0; f < 4; ++f)
    for (int i = 0; i < n; ++i) Append(raw, static_cast<float>(10 * f + i));
  const std::string z = LzfLiterals(raw);
  std::string pcd = "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 5\nHEIGHT 1\n"
                    "POINTS 5\nDATA binary_compressed\n";
  Append(pcd, static_cast<std::uint32_t>(z.size()));
  Append(pcd, static_cast<std::uint32_t>(raw.size()));
  pcd += z;
  auto r = ReadPcd(pcd, "c.pcd");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->cloud.size(), 5u);
  EXPECT_EQ(r->cloud.positions[3], Eigen::Vector3f(3, 13, 23));
  EXPECT_EQ(r->cloud.intensity[4], 34.0f);
  // Corrupt the stream: a back reference before the output start.
  std::string bad = pcd;
  bad[bad.size() - z.size()] = static_cast<char>(0xE0);
  EXPECT_EQ(ReadPcd(bad, "bad.pcd").status().code(), StatusCode::kDataLoss);
}

}  // namespace
}  // namespace symscan
