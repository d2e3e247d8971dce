#include "engine/io/las_writer.h"

#include <gtest/gtest.h>

#include <cstring>

#include "engine/io/las_reader.h"
#include "tests/support/las_builder.h"
#include "tests/support/test_files.h"

namespace symscan {
namespace {

using testing::MakeLas;

template <typename T>
T At(const std::string& s, std::size_t off) {
  T v;
  std::memcpy(&v, s.data() + off, sizeof(T));
  return v;
}

// An independent reading of the output against the LAS 1.4 R15 layout: header fields, the Extra
// Bytes record's descriptors, and each record's extra bytes after its standard part.
struct Checked {
  std::uint32_t point_offset = 0, vlrs = 0;
  std::uint16_t record_length = 0;
  std::uint64_t count = 0;
  std::vector<std::string> names;
  std::vector<int> types;
};

Checked Check(const std::string& las) {
  Checked c;
  EXPECT_EQ(las.substr(0, 4), "LASF");
  EXPECT_EQ(las[24], 1);
  EXPECT_EQ(las[25], 4);
  EXPECT_EQ(At<std::uint16_t>(las, 94), 375);
  c.point_offset = At<std::uint32_t>(las, 96);
  c.vlrs = At<std::uint32_t>(las, 100);
  c.record_length = At<std::uint16_t>(las, 105);
  c.count = At<std::uint64_t>(las, 247);
  std::size_t at = 375;
  for (std::uint32_t k = 0; k < c.vlrs; ++k) {
    const std::string user(las.data() + at + 2, strnlen(las.data() + at + 2, 16));
    const auto id = At<std::uint16_t>(las, at + 18), length = At<std::uint16_t>(las, at + 20);
    if (user == "LASF_Spec" && id == 4) {
      EXPECT_EQ(length % 192, 0);
      for (std::size_t d = 0; d < length; d += 192) {
        c.types.push_back(static_cast<unsigned char>(las[at + 54 + d + 2]));
        c.names.emplace_back(las.data() + at + 54 + d + 4, strnlen(las.data() + at + 54 + d + 4, 32));
      }
    }
    at += 54 + length;
  }
  EXPECT_EQ(at, c.point_offset);
  EXPECT_EQ(las.size(), c.point_offset + c.count * c.record_length);
  return c;
}

TEST(LasWriterTest, LabelsBecomeDocumentedExtraBytesAndThePointsStay) {
  const std::string src = MakeLas(2, 3, 34, {{0, 0, 0}, {1000, 2000, 3000}, {13, -7, 5}}, {0.001, 0.001, 0.001},
                                  {500000, 4000000, 100});
  testing::TempDir dir;
  const std::string out = dir.File("labels.las");
  ASSERT_TRUE(WriteLasWithLabels(out, src, {{.name = "symmetry", .description = "symscan symmetry", .values = {0, -1, 3}},
                                            {.name = "instance", .description = "", .values = {2, -1, 0}}})
                  .ok());
  const std::string las = testing::ReadFile(out);
  const Checked c = Check(las);
  EXPECT_EQ(c.count, 3u);
  EXPECT_EQ(c.record_length, 34 + 8);
  ASSERT_EQ(c.names, (std::vector<std::string>{"symmetry", "instance"}));
  EXPECT_EQ(c.types, (std::vector<int>{6, 6}));
  const std::int32_t sym[3] = {0, -1, 3}, inst[3] = {2, -1, 0};
  for (std::size_t i = 0; i < 3; ++i) {
    const std::size_t rec = c.point_offset + i * c.record_length;
    EXPECT_EQ(las.substr(rec, 34), src.substr(227 + 34 * i, 34)) << "record " << i << " changed";
    EXPECT_EQ(At<std::int32_t>(las, rec + 34), sym[i]);
    EXPECT_EQ(At<std::int32_t>(las, rec + 38), inst[i]);
  }
  // The project's reader reads it back: the same points, scale and offset.
  auto a = ReadLas(src, "src.las"), b = ReadLas(las, "labels.las");
  ASSERT_TRUE(a.ok() && b.ok()) << b.status().ToString();
  ASSERT_EQ(b->cloud.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_LT(((b->cloud.origin + b->cloud.positions[i].cast<double>()) - (a->cloud.origin + a->cloud.positions[i].cast<double>())).norm(), 1e-6);
  EXPECT_EQ(b->las->version_minor, 4);
  EXPECT_EQ(b->las->scale, a->las->scale);
  EXPECT_EQ(b->las->offset, a->las->offset);
}

TEST(LasWriterTest, ExistingExtraBytesAreKeptAndDescribedFirst) {
  // Format 6 with 3 undocumented extra bytes per record, LAS 1.4.
  std::string src = MakeLas(4, 6, 33, {{1, 2, 3}, {4, 5, 6}}, {0.01, 0.01, 0.01}, {0, 0, 0});
  src[375 + 30] = 'a';
  src[375 + 33 + 32] = 'z';
  testing::TempDir dir;
  ASSERT_TRUE(WriteLasWithLabels(dir.File("x.las"), src, {{.name = "symmetry", .description = "", .values = {7, 8}}}).ok());
  const std::string las = testing::ReadFile(dir.File("x.las"));
  const Checked c = Check(las);
  EXPECT_EQ(c.record_length, 33 + 4);
  ASSERT_EQ(c.types, (std::vector<int>{0, 6}));
  EXPECT_EQ(c.names[1], "symmetry");
  EXPECT_EQ(las[c.point_offset + 30], 'a');
  EXPECT_EQ(las[c.point_offset + c.record_length + 32], 'z');
  EXPECT_EQ(At<std::int32_t>(las, c.point_offset + c.record_length + 33), 8);
  EXPECT_EQ(At<std::uint32_t>(las, 107), 0u);  // formats 6-10 keep the legacy count 0
  // Written again, the merged descriptors carry over.
  ASSERT_TRUE(WriteLasWithLabels(dir.File("y.las"), las, {{.name = "instance", .description = "", .values = {1, 2}}}).ok());
  const Checked again = Check(testing::ReadFile(dir.File("y.las")));
  EXPECT_EQ(again.names, (std::vector<std::string>{"", "symmetry", "instance"}));
}

TEST(LasWriterTest, RefusesBadInput) {
  testing::TempDir dir;
  const std::string src = MakeLas(2, 0, 20, {{1, 2, 3}}, {1, 1, 1}, {0, 0, 0});
  EXPECT_EQ(WriteLasWithLabels(dir.File("a.las"), "not a las file", {}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteLasWithLabels(dir.File("a.las"), src, {{.name = "s", .description = "", .values = {1, 2}}}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteLasWithLabels(dir.File("a.las"), src, {{.name = "", .description = "", .values = {1}}}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteLasWithLabels(dir.File("a.las"), src.substr(0, src.size() - 5), {{.name = "s", .description = "", .values = {1}}}).code(),
            StatusCode::kInvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(dir.File("a.las")));
}

}  // namespace
}  // namespace symscan
