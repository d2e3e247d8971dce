#include "engine/io/las_reader.h"

#include <gtest/gtest.h>

#include <cstring>

#include "tests/support/las_builder.h"
#include "tests/support/test_files.h"

namespace symscan {
namespace {

using testing::Append;
using testing::MakeLas;


TEST(LasTest, Format3AppliesScaleOffsetAndOrigin) {
  const std::string las = MakeLas(2, 3, 34, {{0, 0, 0}, {1000, 2000, 3000}, {13, -7, 5}}, {0.001, 0.001, 0.001},
                                  {500000.0, 5400000.0, 100.0});
  auto r = ReadLas(las, "a.las");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->format, "las/1.2/fmt3");
  ASSERT_EQ(r->cloud.size(), 3u);
  // Origin: bounds centre (500000.5, 5400001, 101.5) rounded.
  const Eigen::Vector3d o = r->cloud.origin;
  EXPECT_EQ(o, Eigen::Vector3d(500001, 5400001, 102));
  const Eigen::Vector3d abs2 = o + r->cloud.positions[2].cast<double>();
  EXPECT_NEAR(abs2.x(), 500000.013, 1e-6);
  EXPECT_NEAR(abs2.y(), 5399999.993, 1e-6);
  EXPECT_NEAR(abs2.z(), 100.005, 1e-6);
  EXPECT_EQ(r->cloud.intensity[1], 101.0f);
  EXPECT_EQ(r->cloud.colors[0], (std::array<std::uint8_t, 3>{255, 128, 1}));
}

TEST(LasTest, Las14Format6UsesTheSixtyFourBitCount) {
  const std::string las = MakeLas(4, 6, 30, {{1, 2, 3}, {4, 5, 6}}, {0.01, 0.01, 0.01}, {0, 0, 0});
  auto r = ReadLas(las, "b.las");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->format, "las/1.4/fmt6");
  ASSERT_EQ(r->cloud.size(), 2u);
  EXPECT_NEAR(r->cloud.positions[1].z(), 0.06f, 1e-6);
}

TEST(LasTest, EveryFormatZeroToTenReads) {
  const int sizes[] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
  for (int f = 0; f <= 10; ++f) {
    auto r = ReadLas(MakeLas(4, f, sizes[f] + 3, {{1, 2, 3}}, {1, 1, 1}, {0, 0, 0}), "f.las");
    ASSERT_TRUE(r.ok()) << "format " << f << ": " << r.status().ToString();
    EXPECT_EQ(r->cloud.positions[0], Eigen::Vector3f(1, 2, 3));
  }
}

// Header fields, a WKT CRS record and the classification and return counts (symscan info).
TEST(LasTest, ReportsHeaderRecordsAndPointClasses) {
  std::string las = MakeLas(2, 3, 34, {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}}, {0.01, 0.01, 0.01}, {500000, 4000000, 100});
  const std::size_t header = 227;
  std::memcpy(las.data() + 58, "symscan test", 12);
  // Records: classes 2, 2, 6; return numbers 1, 2, 1 (bits 0-2), 2 returns each (bits 3-5).
  const unsigned char classes[3] = {2, 2, 6}, returns[3] = {1 | 2 << 3, 2 | 2 << 3, 1 | 2 << 3};
  for (std::size_t i = 0; i < 3; ++i) {
    las[header + 34 * i + 14] = static_cast<char>(returns[i]);
    las[header + 34 * i + 15] = static_cast<char>(classes[i]);
  }
  const std::string wkt = "PROJCS[\"WGS 84 / UTM zone 32N\"]";
  std::string vlr(54, '\0');
  std::memcpy(vlr.data() + 2, "LASF_Projection", 15);
  const std::uint16_t id = 2112, length = static_cast<std::uint16_t>(wkt.size() + 1);
  std::memcpy(vlr.data() + 18, &id, 2);
  std::memcpy(vlr.data() + 20, &length, 2);
  std::memcpy(vlr.data() + 22, "OGC WKT", 7);
  vlr += wkt + '\0';
  las.insert(header, vlr);
  const std::uint32_t offset = static_cast<std::uint32_t>(header + vlr.size()), vlrs = 1;
  std::memcpy(las.data() + 96, &offset, 4);
  std::memcpy(las.data() + 100, &vlrs, 4);
  auto r = ReadLas(las, "crs.las");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->las.has_value());
  const LasInfo& l = *r->las;
  EXPECT_EQ(l.version_minor, 2);
  EXPECT_EQ(l.point_format, 3);
  EXPECT_EQ(l.record_length, 34);
  EXPECT_DOUBLE_EQ(l.scale.x(), 0.01);
  EXPECT_DOUBLE_EQ(l.offset.y(), 4000000);
  EXPECT_EQ(l.generating_software, "symscan test");
  ASSERT_EQ(l.vlrs.size(), 1u);
  EXPECT_EQ(l.vlrs[0].user_id, "LASF_Projection");
  EXPECT_EQ(l.vlrs[0].record_id, 2112);
  EXPECT_EQ(l.vlrs[0].description, "OGC WKT");
  EXPECT_EQ(l.crs_kind, "wkt");
  EXPECT_EQ(l.crs_wkt, wkt);
  EXPECT_EQ(r->classification, (std::vector<std::uint8_t>{2, 2, 6}));
  EXPECT_EQ(l.classification_counts[2], 2u);
  EXPECT_EQ(l.classification_counts[6], 1u);
  EXPECT_EQ(l.return_counts[1], 2u);
  EXPECT_EQ(l.return_counts[2], 1u);
  EXPECT_EQ(LasPointFields(3).back(), "blue");
  EXPECT_EQ(LasPointFields(10).back(), "z_t");
  EXPECT_TRUE(LasPointFields(11).empty());
  // A VLR whose length runs past the end is ignored, not read out of bounds.
  std::string broken = las;
  const std::uint16_t huge = 60000;
  std::memcpy(broken.data() + header + 20, &huge, 2);
  auto b = ReadLas(broken, "broken.las");
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_TRUE(b->las->vlrs.empty());
  // LAS 1.4 EVLRs at absurd offsets and lengths are skipped.
  for (const std::uint64_t start : {std::uint64_t{1} << 63, ~std::uint64_t{0} - 10, std::uint64_t{375}}) {
    std::string l14 = MakeLas(4, 6, 30, {{1, 2, 3}}, {1, 1, 1}, {0, 0, 0});
    const std::uint32_t evlrs = 3;
    std::memcpy(l14.data() + 235, &start, 8);
    std::memcpy(l14.data() + 243, &evlrs, 4);
    auto e = ReadLas(l14, "evlr.las");
    ASSERT_TRUE(e.ok()) << e.status().ToString();
    EXPECT_TRUE(e->las->vlrs.empty());
  }
}

TEST(LasTest, RefusesUnsupportedAndBrokenFiles) {
  auto fmt11 = ReadLas(MakeLas(4, 11, 80, {{1, 2, 3}}, {1, 1, 1}, {0, 0, 0}), "x.las");
  EXPECT_EQ(fmt11.status().code(), StatusCode::kUnimplemented);
  EXPECT_NE(fmt11.status().message().find("point format 11"), std::string::npos);
  auto laz = ReadLas(MakeLas(2, 3 | 0x80, 34, {{1, 2, 3}}, {1, 1, 1}, {0, 0, 0}), "x.laz");
  EXPECT_EQ(laz.status().code(), StatusCode::kUnimplemented);
  EXPECT_NE(laz.status().message().find("LAZ"), std::string::npos);
  auto short_rec = ReadLas(MakeLas(2, 1, 20, {{1, 2, 3}}, {1, 1, 1}, {0, 0, 0}), "x.las");
  EXPECT_EQ(short_rec.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(short_rec.status().message().find("point record length 20 < 28 required by format 1"), std::string::npos);
  auto lying = ReadLas(MakeLas(2, 0, 20, {{1, 2, 3}}, {1, 1, 1}, {0, 0, 0}, 1000000), "x.las");
  EXPECT_EQ(lying.status().code(), StatusCode::kDataLoss);
  std::string trunc = MakeLas(2, 0, 20, {{1, 2, 3}}, {1, 1, 1}, {0, 0, 0});
  EXPECT_EQ(ReadLas(trunc.substr(0, 100), "x.las").status().code(), StatusCode::kDataLoss);
  auto zero_scale = ReadLas(MakeLas(2, 0, 20, {{1, 2, 3}}, {0, 1, 1}, {0, 0, 0}), "x.las");
  EXPECT_EQ(zero_scale.status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
