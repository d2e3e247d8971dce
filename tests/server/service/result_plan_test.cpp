// ResultPlan on real result directories (stored_result.pb plus the engine's out/ files, as
// JobRunner leaves them): the chunk sequence of each view, chunk contents read back from the
// files, and the errors of missing, corrupt and shrunken results.
#include "server/service/result_plan.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <map>

#include "engine/io/ply_writer.h"
#include "tests/support/test_files.h"

namespace symscan::server {
namespace {
namespace fs = std::filesystem;

const Eigen::Vector3d kOrigin(500000.0, 5200000.0, 40.0);

PointCloud Cloud(std::size_t n, bool normals) {
  PointCloud c;
  c.origin = kOrigin;
  for (std::size_t i = 0; i < n; ++i) {
    c.positions.emplace_back(0.001f * static_cast<float>(i % 1000), 0.002f * static_cast<float>(i / 1000), 0.5f);
    if (normals) c.normals.emplace_back(0.0f, 0.0f, 1.0f);
  }
  return c;
}

template <typename T>
std::vector<T> Unpack(const std::string& bytes) {
  std::vector<T> v(bytes.size() / sizeof(T));
  std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
  return v;
}

class ResultPlanTest : public ::testing::Test {
 protected:
  std::string dir() const { return tmp_.File("result"); }
  void WriteStored(const v1::StoredResult& s) {
    fs::create_directories(dir() + "/out");
    testing::WriteFile(dir() + "/stored_result.pb", s.SerializeAsString());
  }
  void AddFile(v1::StoredResult& s, const std::string& name, const std::string& bytes) {
    fs::create_directories(dir() + "/out");
    testing::WriteFile(dir() + "/out/" + name, bytes);
    v1::ResultFile& f = *s.add_files();
    f.set_name(name);
    f.set_size(bytes.size());
  }
  // A detect result: one symmetry whose urshape has `urshape` points, and labels for
  // `labelled` points (symmetry = i % 3 - 1, instance = i % 5).
  v1::StoredResult Detect(std::size_t urshape, std::size_t labelled) {
    v1::StoredResult s;
    s.mutable_manifest()->set_kind(v1::JOB_KIND_DETECT);
    s.mutable_manifest()->set_symmetries(1);
    s.mutable_manifest()->set_labelled_points(labelled);
    for (int k = 0; k < 3; ++k) s.mutable_manifest()->add_origin(kOrigin[k]);
    s.add_urshape_points(urshape);
    v1::Instances& is = *s.add_symmetries();
    is.set_score(7.5);
    is.add_instances()->set_id(0);
    is.add_instances()->set_id(1);
    s.mutable_relations()->add_relations()->set_support(42);
    fs::create_directories(dir() + "/out");
    EXPECT_TRUE(WritePly(dir() + "/out/urshape_0.ply", Cloud(urshape, true), {}, {.absolute = true}).ok());
    std::vector<std::int32_t> sym(labelled), inst(labelled);
    for (std::size_t i = 0; i < labelled; ++i) {
      sym[i] = static_cast<std::int32_t>(i % 3) - 1;
      inst[i] = static_cast<std::int32_t>(i % 5);
    }
    EXPECT_TRUE(WritePly(dir() + "/out/labels.ply", Cloud(labelled, false),
                         {{"scalar_symmetry", sym}, {"scalar_instance", inst}}, {.absolute = true})
                    .ok());
    AddFile(s, "result.json", "{}\n");
    return s;
  }
  testing::TempDir tmp_;
};

TEST_F(ResultPlanTest, FilesViewSendsEachFileInMegabyteChunks) {
  v1::StoredResult s;
  s.mutable_manifest()->set_kind(v1::JOB_KIND_FEATURES);
  std::string big(ResultPlan::kFileChunkBytes * 2 + 12345, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 7 + i / 977);
  AddFile(s, "stats.json", "{\"a\": 1}\n");
  AddFile(s, "lines.ply", big);
  AddFile(s, "empty.txt", "");
  WriteStored(s);

  auto plan = ResultPlan::Load(dir(), v1::RESULT_VIEW_STRUCTURED);  // features results are files in every view
  ASSERT_TRUE(plan.ok()) << plan.status().ToString();
  ASSERT_EQ(plan->size(), 1u + 1u + 3u + 1u);
  auto manifest = plan->Chunk(0);
  ASSERT_TRUE(manifest.ok());
  ASSERT_TRUE(manifest->has_manifest());
  EXPECT_EQ(manifest->manifest().total_chunks(), plan->size());
  EXPECT_EQ(manifest->manifest().files_size(), 3);

  std::map<std::string, std::string> got;
  for (std::uint64_t i = 1; i < plan->size(); ++i) {
    auto c = plan->Chunk(i);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    ASSERT_TRUE(c->has_file());
    EXPECT_EQ(c->index(), i);
    std::string& into = got[c->file().name()];
    EXPECT_EQ(c->file().offset(), into.size()) << i;
    EXPECT_LE(c->file().data().size(), ResultPlan::kFileChunkBytes);
    into += c->file().data();
  }
  EXPECT_EQ(got["stats.json"], "{\"a\": 1}\n");
  EXPECT_EQ(got["lines.ply"], big);
  EXPECT_EQ(got.count("empty.txt"), 1u);
  EXPECT_EQ(got["empty.txt"], "");
  EXPECT_EQ(plan->Chunk(plan->size()).status().code(), StatusCode::kInvalidArgument);
}

TEST_F(ResultPlanTest, StructuredViewSendsUrshapesInstancesLabelsAndRelations) {
  const std::size_t urshape = ResultPlan::kUrshapeChunkPoints + 1000;
  const std::size_t labelled = ResultPlan::kLabelChunkPoints + 777;
  WriteStored(Detect(urshape, labelled));
  auto plan = ResultPlan::Load(dir(), v1::RESULT_VIEW_STRUCTURED);
  ASSERT_TRUE(plan.ok()) << plan.status().ToString();
  // manifest, 2 urshape chunks, instances, 2 label chunks, relations.
  ASSERT_EQ(plan->size(), 7u);
  std::vector<v1::ResultChunk> chunks;
  for (std::uint64_t i = 0; i < plan->size(); ++i) {
    auto c = plan->Chunk(i);
    ASSERT_TRUE(c.ok()) << i << ": " << c.status().ToString();
    chunks.push_back(*c);
  }
  EXPECT_TRUE(chunks[0].has_manifest());
  const PointCloud expected = Cloud(std::max(urshape, labelled), false);
  std::size_t point = 0;
  for (int k : {1, 2}) {
    ASSERT_TRUE(chunks[k].has_urshape_points()) << k;
    const v1::UrshapePoints& u = chunks[k].urshape_points();
    EXPECT_EQ(u.symmetry(), 0u);
    EXPECT_EQ(u.last(), k == 2);
    const auto pos = Unpack<float>(u.positions());
    const auto nrm = Unpack<float>(u.normals());
    ASSERT_EQ(pos.size(), nrm.size());
    for (std::size_t i = 0; i < pos.size() / 3; ++i, ++point) {
      // Stored absolute, streamed relative to the job's origin.
      for (int a = 0; a < 3; ++a) ASSERT_NEAR(pos[3 * i + a], expected.positions[point][a], 1e-4) << point;
      ASSERT_EQ(nrm[3 * i + 2], 1.0f);
    }
  }
  EXPECT_EQ(point, urshape);
  ASSERT_TRUE(chunks[3].has_instances());
  EXPECT_EQ(chunks[3].instances().instances_size(), 2);
  EXPECT_DOUBLE_EQ(chunks[3].instances().score(), 7.5);
  point = 0;
  for (int k : {4, 5}) {
    ASSERT_TRUE(chunks[k].has_labels()) << k;
    const v1::Labels& l = chunks[k].labels();
    EXPECT_EQ(l.first_point(), point);
    const auto sym = Unpack<std::int32_t>(l.symmetry());
    const auto inst = Unpack<std::int32_t>(l.instance());
    ASSERT_EQ(sym.size(), inst.size());
    ASSERT_EQ(Unpack<float>(l.positions()).size(), 3 * sym.size());
    for (std::size_t i = 0; i < sym.size(); ++i, ++point) {
      ASSERT_EQ(sym[i], static_cast<std::int32_t>(point % 3) - 1) << point;
      ASSERT_EQ(inst[i], static_cast<std::int32_t>(point % 5)) << point;
    }
  }
  EXPECT_EQ(point, labelled);
  ASSERT_TRUE(chunks[6].has_relations());
  EXPECT_EQ(chunks[6].relations().relations(0).support(), 42u);
  // The files view of the same job: the manifest and result.json.
  auto files = ResultPlan::Load(dir(), v1::RESULT_VIEW_FILES);
  ASSERT_TRUE(files.ok());
  EXPECT_EQ(files->size(), 2u);
}

TEST_F(ResultPlanTest, TheSequenceIsTheSameOnEveryLoad) {
  WriteStored(Detect(100, 200));
  auto a = ResultPlan::Load(dir(), v1::RESULT_VIEW_STRUCTURED);
  auto b = ResultPlan::Load(dir(), v1::RESULT_VIEW_STRUCTURED);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), b->size());
  // A resumed stream asks for chunk i of a fresh plan and gets the same bytes.
  for (std::uint64_t i = a->size(); i-- > 0;) EXPECT_EQ(a->Chunk(i)->SerializeAsString(), b->Chunk(i)->SerializeAsString()) << i;
}

TEST_F(ResultPlanTest, MissingCorruptAndShrunkenResultsAreNamed) {
  EXPECT_EQ(ResultPlan::Load(dir(), v1::RESULT_VIEW_FILES).status().code(), StatusCode::kNotFound);
  fs::create_directories(dir());
  testing::WriteFile(dir() + "/stored_result.pb", "\xff\xff\xff not a message");
  EXPECT_EQ(ResultPlan::Load(dir(), v1::RESULT_VIEW_FILES).status().code(), StatusCode::kDataLoss);

  v1::StoredResult s;
  s.mutable_manifest()->set_kind(v1::JOB_KIND_FEATURES);
  AddFile(s, "stats.json", std::string(1000, 'x'));
  WriteStored(s);
  auto plan = ResultPlan::Load(dir(), v1::RESULT_VIEW_FILES);
  ASSERT_TRUE(plan.ok());
  testing::WriteFile(dir() + "/out/stats.json", std::string(10, 'x'));
  EXPECT_EQ(plan->Chunk(1).status().code(), StatusCode::kDataLoss);

  WriteStored(Detect(10, 10));
  auto detect = ResultPlan::Load(dir(), v1::RESULT_VIEW_STRUCTURED);
  ASSERT_TRUE(detect.ok());
  fs::remove(dir() + "/out/labels.ply");
  std::uint64_t labels_chunk = 0;
  for (std::uint64_t i = 0; i < detect->size(); ++i)
    if (auto c = detect->Chunk(i); !c.ok()) labels_chunk = i;
  EXPECT_EQ(labels_chunk, 3u);
}

}  // namespace
}  // namespace symscan::server
