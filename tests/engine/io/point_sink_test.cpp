#include "engine/io/point_sink.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace symscan::io_internal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool Contains(const Status& s, const std::string& part) { return s.message().find(part) != std::string::npos; }

TEST(PointSinkTest, SmallCoordinatesKeepTheZeroOrigin) {
  const ReadOptions o;
  PointSink sink(o, "ReadTest", "a.xyz");
  ASSERT_TRUE(sink.Add(0, {1.5, -2, 3}, nullptr, nullptr, nullptr));
  ASSERT_TRUE(sink.Add(1, {9999, 0, 0}, nullptr, nullptr, nullptr));
  EXPECT_TRUE(sink.origin_fixed());
  PointCloud c = sink.TakeCloud();
  EXPECT_EQ(c.origin, Eigen::Vector3d::Zero());
  EXPECT_EQ(c.positions[0], Eigen::Vector3f(1.5f, -2, 3));
  EXPECT_EQ(c.positions[1], Eigen::Vector3f(9999, 0, 0));
}

TEST(PointSinkTest, GeoreferencedPointsAreStoredRelativeToTheRoundedFirstPoint) {
  const ReadOptions o;
  PointSink sink(o, "ReadTest", "utm.xyz");
  ASSERT_TRUE(sink.Add(0, {500000.013, 5400000.5, 99.4}, nullptr, nullptr, nullptr));
  ASSERT_TRUE(sink.Add(1, {500000.014, 5400001.0, 99.4}, nullptr, nullptr, nullptr));
  EXPECT_EQ(sink.origin(), Eigen::Vector3d(500000, 5400001, 99));  // 5400000.5 rounds away from zero
  const PointCloud c = sink.TakeCloud();
  EXPECT_NEAR(c.positions[0].x(), 0.013f, 1e-6);
  EXPECT_NEAR(c.positions[1].x() - c.positions[0].x(), 0.001f, 1e-6);  // millimetres survive
  EXPECT_NEAR(c.positions[0].y(), -0.5f, 1e-6);
}

TEST(PointSinkTest, AGivenOriginWinsOverSuggestions) {
  ReadOptions o;
  o.origin = Eigen::Vector3d(100, 200, 300);
  PointSink sink(o, "ReadTest", "o.xyz");
  EXPECT_TRUE(sink.origin_fixed());
  sink.SuggestOrigin({1e6, 1e6, 1e6});
  ASSERT_TRUE(sink.Add(0, {101, 202, 303}, nullptr, nullptr, nullptr));
  const PointCloud c = sink.TakeCloud();
  EXPECT_EQ(c.origin, Eigen::Vector3d(100, 200, 300));
  EXPECT_EQ(c.positions[0], Eigen::Vector3f(1, 2, 3));
}

TEST(PointSinkTest, ASuggestedOriginIsUsedOnlyWhenFiniteAndFar) {
  const ReadOptions o;
  PointSink far(o, "ReadTest", "las");
  far.SuggestOrigin({kNaN, 0, 0});  // ignored: the first point decides
  EXPECT_FALSE(far.origin_fixed());
  far.SuggestOrigin({300000.6, 20, 0});
  EXPECT_TRUE(far.origin_fixed());
  EXPECT_EQ(far.origin(), Eigen::Vector3d(300001, 20, 0));
  ASSERT_TRUE(far.Add(0, {700000.0, 0, 0}, nullptr, nullptr, nullptr));  // does not move the origin again
  EXPECT_EQ(far.origin(), Eigen::Vector3d(300001, 20, 0));
  PointSink near(o, "ReadTest", "las");
  near.SuggestOrigin({12, 20, 0});  // below auto_origin_threshold: (0,0,0), and fixed
  EXPECT_TRUE(near.origin_fixed());
  ASSERT_TRUE(near.Add(0, {500000, 0, 0}, nullptr, nullptr, nullptr));
  EXPECT_EQ(near.origin(), Eigen::Vector3d::Zero());
}

TEST(PointSinkTest, AttributesStayAlignedAndNormalsAreUnit) {
  const ReadOptions o;
  PointSink sink(o, "ReadTest", "n.ply");
  sink.Reserve(2, true, true, true);
  const Eigen::Vector3d n0(0, 0, 5), n1(0, 0, 0);
  const float i0 = 0.25f, i1 = 4.0f;
  const std::array<std::uint8_t, 3> c0{1, 2, 3}, c1{250, 251, 252};
  ASSERT_TRUE(sink.Add(0, {0, 0, 0}, &n0, &i0, &c0));
  ASSERT_TRUE(sink.Add(1, {1, 0, 0}, &n1, &i1, &c1));
  EXPECT_EQ(sink.kept(), 2u);
  const PointCloud c = sink.TakeCloud();
  ASSERT_TRUE(c.has_normals() && c.has_intensity() && c.has_colors());
  EXPECT_EQ(c.normals[0], Eigen::Vector3f(0, 0, 1));
  EXPECT_EQ(c.normals[1], Eigen::Vector3f::Zero());  // a zero normal stays zero, never NaN
  EXPECT_EQ(c.intensity[1], 4.0f);
  EXPECT_EQ(c.colors[1], c1);
}

TEST(PointSinkTest, DroppedRecordsAreCountedAndKeptPointsRememberTheirRecord) {
  const ReadOptions o;  // non_finite = kDrop
  PointSink sink(o, "ReadTest", "d.xyz");
  sink.TrackIndexMap();
  const Eigen::Vector3d bad_normal(kNaN, 0, 1), good_normal(0, 0, 1);
  ASSERT_TRUE(sink.Add(0, {0, 0, 0}, &good_normal, nullptr, nullptr));
  ASSERT_TRUE(sink.Add(1, {kNaN, 0, 0}, &good_normal, nullptr, nullptr));
  ASSERT_TRUE(sink.Add(2, {2, 0, 0}, &good_normal, nullptr, nullptr));
  ASSERT_TRUE(sink.Add(3, {3, 0, 0}, &bad_normal, nullptr, nullptr));  // a NaN normal drops the point too
  ASSERT_TRUE(sink.Add(4, {4, std::numeric_limits<double>::infinity(), 0}, &good_normal, nullptr, nullptr));
  ASSERT_TRUE(sink.Add(5, {5, 0, 0}, &good_normal, nullptr, nullptr));
  EXPECT_TRUE(sink.status().ok());
  EXPECT_EQ(sink.kept(), 3u);
  EXPECT_EQ(sink.dropped(), 3u);
  EXPECT_EQ(sink.index_map(), (std::vector<std::int64_t>{0, -1, 1, -1, -1, 2}));
  EXPECT_EQ(sink.TakeSourceIndex(), (std::vector<std::uint64_t>{0, 2, 5}));
  const PointCloud c = sink.TakeCloud();
  EXPECT_EQ(c.positions[2], Eigen::Vector3f(5, 0, 0));
  EXPECT_EQ(c.normals.size(), 3u);
}

TEST(PointSinkTest, NoDropMeansNoSourceIndex) {
  const ReadOptions o;
  PointSink sink(o, "ReadTest", "ok.xyz");
  for (std::size_t i = 0; i < 4; ++i) ASSERT_TRUE(sink.Add(i, {double(i), 0, 0}, nullptr, nullptr, nullptr));
  EXPECT_EQ(sink.dropped(), 0u);
  EXPECT_TRUE(sink.TakeSourceIndex().empty());
}

TEST(PointSinkTest, TheRejectPolicyFailsNamingReaderRecordAndFile) {
  ReadOptions o;
  o.non_finite = NonFinitePolicy::kReject;
  PointSink sink(o, "ReadTest", "scan.xyz");
  ASSERT_TRUE(sink.Add(0, {0, 0, 0}, nullptr, nullptr, nullptr));
  EXPECT_FALSE(sink.Add(1, {0, kNaN, 0}, nullptr, nullptr, nullptr));
  EXPECT_EQ(sink.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(sink.status().message(),
            "ReadTest: non-finite coordinate or normal in record 1 of scan.xyz (non_finite policy is 'reject')");
  EXPECT_EQ(sink.kept(), 1u);
}

TEST(PointSinkTest, DeclaredCountsBeyondTheLimitOrTheDataAreRefused) {
  EXPECT_TRUE(CheckDeclaredCount("ReadTest", "a.ply", "vertices", 100, 100, 1200, 12).ok());
  EXPECT_TRUE(CheckDeclaredCount("ReadTest", "a.ply", "vertices", 0, 100, 0, 12).ok());
  const Status limit = CheckDeclaredCount("ReadTest", "a.ply", "vertices", 101, 100, 1 << 20, 12);
  EXPECT_EQ(limit.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(limit.message(), "ReadTest: a.ply declares 101 vertices, more than the limit of 100");
  const Status lying = CheckDeclaredCount("ReadTest", "a.ply", "vertices", 101, 1000, 1211, 12);
  EXPECT_EQ(lying.code(), StatusCode::kDataLoss);
  EXPECT_TRUE(Contains(lying, "declares 101 vertices but only 1211 bytes follow the header")) << lying.message();
  // Without a minimum record size only the limit applies.
  EXPECT_TRUE(CheckDeclaredCount("ReadTest", "a.txt", "points", 1000, 1000, 0, 0).ok());
}

TEST(PointSinkTest, FacesAreRemappedAndThoseOnDroppedOrRepeatedVerticesRemoved) {
  std::vector<std::array<std::uint32_t, 3>> faces = {{0, 1, 2}, {1, 3, 2}, {2, 4, 5}, {4, 4, 5}, {5, 2, 4}};
  const std::vector<std::int64_t> map = {0, 1, -1, 2, 3, 4};  // vertex 2 was dropped
  ASSERT_TRUE(RemapFaces("ReadTest", "m.ply", &map, 0, faces).ok());
  EXPECT_EQ(faces, (std::vector<std::array<std::uint32_t, 3>>{}));  // every face but {4,4,5} uses vertex 2
  faces = {{0, 1, 3}, {4, 4, 5}, {3, 4, 5}};
  ASSERT_TRUE(RemapFaces("ReadTest", "m.ply", &map, 0, faces).ok());
  EXPECT_EQ(faces, (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {2, 3, 4}}));
  faces = {{0, 1, 2}, {1, 2, 3}};
  ASSERT_TRUE(RemapFaces("ReadTest", "m.ply", nullptr, 4, faces).ok());
  EXPECT_EQ(faces.size(), 2u);
}

TEST(PointSinkTest, AFaceBeyondTheVerticesIsRefusedByIndex) {
  std::vector<std::array<std::uint32_t, 3>> faces = {{0, 1, 2}, {1, 2, 7}};
  const Status s = RemapFaces("ReadTest", "m.off", nullptr, 4, faces);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "ReadTest: face 1 of m.off references vertex 7 but there are only 4");
  const std::vector<std::int64_t> map = {0, 1, 2};
  faces = {{0, 1, 3}};
  const Status mapped = RemapFaces("ReadTest", "m.off", &map, 99, faces);
  EXPECT_EQ(mapped.code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(mapped, "references vertex 3 but there are only 3")) << mapped.message();
}

}  // namespace
}  // namespace symscan::io_internal
