// A finished engine job -> StoredResult: the manifest's counts, the per-symmetry instances and
// relations, and the output directory's files (JSON documents first, each with size and sha256).
#include "server/convert/job_result.h"

#include <gtest/gtest.h>

#include "server/uploads/sha256.h"
#include "tests/support/test_files.h"

namespace symscan::server {
namespace {

// A detect outcome with two symmetries (2 and 3 instances, one a reflection) and two relations.
JobOutcome DetectOutcome() {
  JobOutcome o;
  o.kind = JobKind::kDetect;
  DetectResult d;
  d.features.cloud.positions.assign(5, Eigen::Vector3f::Zero());
  d.features.cloud.origin = Eigen::Vector3d(500000.5, 4.25, -3);
  d.features.timings = {{"read", 0.5}, {"normals", 1.5}};
  d.timings = {{"symmetry_detection", 2.0}};
  DetectedSymmetry a, b;
  a.score = 12;
  a.instances = {RigidTransform(), RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), 1.0)};
  a.instance_points = {40, 38};
  a.urshape_points = {0, 1, 2};
  b.score = 7;
  b.instances = {RigidTransform(), RigidTransform::Translation({1, 0, 0}), RigidTransform::Translation({2, 0, 0})};
  b.instance_points = {10, 9};  // one short: the missing count is 0
  b.urshape_points = {3};
  d.detection.symmetries = {a, b};
  d.detection.relations = {{RigidTransform::Translation({1, 0, 0}), 0.75, 1},
                           {RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), 1.0), 0.5, -1}};
  o.detect = std::move(d);
  return o;
}

v1::Job JobWithSeed(std::uint64_t seed) {
  v1::Job job;
  job.set_id("job-1");
  job.mutable_parameters()->set_seed(seed);
  return job;
}

class JobResultTest : public ::testing::Test {
 protected:
  void Write(const std::string& name, const std::string& bytes) { testing::WriteFile(tmp_.File(name), bytes); }
  std::string dir() const { return tmp_.path().string(); }
  testing::TempDir tmp_;
};

TEST_F(JobResultTest, ADetectJobListsCountsInstancesRelationsAndFiles) {
  Write("result.json", "{\"format\": \"symscan.result/1\"}\n");
  Write("labels.bin", std::string(20, '\1'));
  Write("b.json", "{}");
  Write("instances.ply", "ply\n");
  auto r = BuildStoredResult(DetectOutcome(), JobWithSeed(9), dir());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const v1::Manifest& m = r->manifest();
  EXPECT_EQ(m.kind(), v1::JOB_KIND_DETECT);
  EXPECT_EQ(m.parameters().seed(), 9u);
  EXPECT_EQ(m.result_json(), "{\"format\": \"symscan.result/1\"}\n");
  EXPECT_EQ(m.symmetries(), 2u);
  EXPECT_EQ(m.instances(), 5u);
  EXPECT_EQ(m.relations(), 2u);
  EXPECT_EQ(m.labelled_points(), 5u);
  ASSERT_EQ(m.origin_size(), 3);
  EXPECT_DOUBLE_EQ(m.origin(0), 500000.5);
  EXPECT_DOUBLE_EQ(m.origin(1), 4.25);
  EXPECT_DOUBLE_EQ(m.origin(2), -3);
  // The features' stages, then the detection's.
  ASSERT_EQ(m.timings_size(), 3);
  EXPECT_EQ(m.timings(0).stage(), "read");
  EXPECT_EQ(m.timings(2).stage(), "symmetry_detection");
  EXPECT_DOUBLE_EQ(m.timings(2).seconds(), 2.0);

  ASSERT_EQ(r->symmetries_size(), 2);
  const v1::Instances& a = r->symmetries(0);
  EXPECT_EQ(a.symmetry(), 0u);
  EXPECT_DOUBLE_EQ(a.score(), 12);
  ASSERT_EQ(a.instances_size(), 2);
  EXPECT_FALSE(a.instances(0).reflection());
  EXPECT_TRUE(a.instances(1).reflection());
  EXPECT_EQ(a.instances(1).points(), 38u);
  ASSERT_EQ(a.instances(1).transform_size(), 16);
  const auto row_major = RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), 1.0).RowMajor();
  for (int k = 0; k < 16; ++k) EXPECT_DOUBLE_EQ(a.instances(1).transform(k), row_major[k]) << k;
  const v1::Instances& b = r->symmetries(1);
  ASSERT_EQ(b.instances_size(), 3);
  EXPECT_EQ(b.instances(2).id(), 2u);
  EXPECT_EQ(b.instances(2).points(), 0u);
  EXPECT_DOUBLE_EQ(b.instances(2).transform(3), 2.0);  // the x translation
  ASSERT_EQ(r->urshape_points_size(), 2);
  EXPECT_EQ(r->urshape_points(0), 3u);
  EXPECT_EQ(r->urshape_points(1), 1u);

  ASSERT_EQ(r->relations().relations_size(), 2);
  EXPECT_DOUBLE_EQ(r->relations().relations(0).support(), 0.75);
  EXPECT_EQ(r->relations().relations(0).symmetry(), 1);
  EXPECT_FALSE(r->relations().relations(0).reflection());
  EXPECT_TRUE(r->relations().relations(1).reflection());
  EXPECT_EQ(r->relations().relations(1).symmetry(), -1);

  // JSON documents first, each group by name.
  ASSERT_EQ(r->files_size(), 4);
  const char* order[] = {"b.json", "result.json", "instances.ply", "labels.bin"};
  for (int i = 0; i < 4; ++i) {
    const v1::ResultFile& f = r->files(i);
    EXPECT_EQ(f.name(), order[i]);
    EXPECT_EQ(f.size(), std::filesystem::file_size(tmp_.File(order[i])));
    auto sha = Sha256File(tmp_.File(order[i]));
    ASSERT_TRUE(sha.ok());
    EXPECT_EQ(f.sha256(), *sha) << order[i];
  }
}

TEST_F(JobResultTest, AFeaturesJobCarriesItsStatsJson) {
  Write("stats.json", "{\"lines\": 3}");
  Write("lines.ply", "ply\n");
  JobOutcome o;
  o.kind = JobKind::kFeatures;
  FeaturesResult f;
  f.cloud.positions.assign(3, Eigen::Vector3f::Zero());
  f.cloud.origin = Eigen::Vector3d(1, 2, 3);
  f.timings = {{"read", 0.25}};
  o.features = std::move(f);
  auto r = BuildStoredResult(o, JobWithSeed(1), dir());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->manifest().kind(), v1::JOB_KIND_FEATURES);
  EXPECT_EQ(r->manifest().stats_json(), "{\"lines\": 3}");
  EXPECT_TRUE(r->manifest().result_json().empty());
  EXPECT_EQ(r->manifest().symmetries(), 0u);
  EXPECT_EQ(r->symmetries_size(), 0);
  ASSERT_EQ(r->manifest().timings_size(), 1);
  EXPECT_DOUBLE_EQ(r->manifest().origin(2), 3);
  ASSERT_EQ(r->files_size(), 2);
  EXPECT_EQ(r->files(0).name(), "stats.json");
  EXPECT_EQ(r->files(1).name(), "lines.ply");
}

TEST_F(JobResultTest, AMissingDocumentIsNotFoundAndNamesIt) {
  auto r = BuildStoredResult(DetectOutcome(), JobWithSeed(1), dir());
  ASSERT_EQ(r.status().code(), StatusCode::kNotFound);
  EXPECT_NE(r.status().message().find("result.json"), std::string::npos) << r.status().message();
}

TEST_F(JobResultTest, AnOutcomeWithoutAResultIsInternal) {
  JobOutcome empty;
  EXPECT_EQ(BuildStoredResult(empty, JobWithSeed(1), dir()).status().code(), StatusCode::kInternal);
}

}  // namespace
}  // namespace symscan::server
