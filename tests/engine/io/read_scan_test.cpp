#include "engine/io/read_scan.h"

#include <gtest/gtest.h>

#include "engine/io/ply_writer.h"
#include "tests/support/test_files.h"

namespace symscan {
namespace {

bool Contains(const Status& s, const std::string& part) { return s.message().find(part) != std::string::npos; }

const char kXyz[] = "1 2 3\n4 5 6\n7 8 9\n";
const char kObj[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
const char kOff[] = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
const char kStl[] = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
const char kPcd[] = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n";
const char kPly[] = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";

TEST(ReadScanTest, EmptyMissingAndDirectory) {
  testing::TempDir dir;
  testing::WriteFile(dir.File("empty.ply"), "");
  auto e = ReadScan(dir.File("empty.ply"));
  EXPECT_EQ(e.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(e.status().message().find("empty"), std::string::npos);
  EXPECT_EQ(ReadScan(dir.File("nope.ply")).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(ReadScan(dir.path().string()).status().code(), StatusCode::kInvalidArgument);
  testing::WriteFile(dir.File("x.weird"), "hello");
  EXPECT_EQ(ReadScan(dir.File("x.weird")).status().code(), StatusCode::kInvalidArgument);
}

TEST(ReadScanTest, TheExtensionPicksTheReaderCaseInsensitively) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"a.xyz", "xyz"}, {"a.TXT", "xyz"}, {"a.asc", "xyz"}, {"a.csv", "xyz"}, {"a.pts", "pts"}};
  for (const auto& [name, format] : cases) {
    auto r = ReadScanFromMemory(kXyz, name);
    ASSERT_TRUE(r.ok()) << name << ": " << r.status().ToString();
    EXPECT_EQ(r->format, format) << name;
    EXPECT_EQ(r->cloud.size(), 3u) << name;
  }
  auto obj = ReadScanFromMemory(kObj, "m.OBJ");
  ASSERT_TRUE(obj.ok()) << obj.status().ToString();
  EXPECT_EQ(obj->format, "obj");
  ASSERT_TRUE(obj->mesh.has_value());
  EXPECT_EQ(obj->mesh->faces.size(), 1u);
  auto stl = ReadScanFromMemory(kStl, "m.stl");
  ASSERT_TRUE(stl.ok()) << stl.status().ToString();
  EXPECT_EQ(stl->format, "stl/ascii");
  auto pcd = ReadScanFromMemory(kPcd, "p.pcd");
  ASSERT_TRUE(pcd.ok()) << pcd.status().ToString();
  EXPECT_EQ(pcd->format, "pcd/ascii");
  EXPECT_EQ(pcd->cloud.positions[0], Eigen::Vector3f(1, 2, 3));
}

TEST(ReadScanTest, TheContentWinsOverAMisleadingExtension) {
  auto ply = ReadScanFromMemory(kPly, "really_a_ply.xyz");
  ASSERT_TRUE(ply.ok()) << ply.status().ToString();
  EXPECT_EQ(ply->format, "ply/ascii");
  auto crlf = ReadScanFromMemory("ply\r\nformat ascii 1.0\r\nelement vertex 0\r\nproperty float x\r\nproperty float y\r\n"
                                 "property float z\r\nend_header\r\n",
                                 "windows.txt");
  ASSERT_TRUE(crlf.ok()) << crlf.status().ToString();
  EXPECT_EQ(crlf->format, "ply/ascii");
  // LAS magic goes to the LAS reader whatever the name; this header is cut short.
  auto las = ReadScanFromMemory(std::string("LASF") + std::string(50, '\0'), "scan.xyz");
  ASSERT_FALSE(las.ok());
  EXPECT_EQ(las.status().message().rfind("ReadLas", 0), 0u) << las.status().message();
  // Without an extension, PCD and OFF are known by their first line.
  auto pcd = ReadScanFromMemory(kPcd, "no_extension");
  ASSERT_TRUE(pcd.ok()) << pcd.status().ToString();
  EXPECT_EQ(pcd->format, "pcd/ascii");
  auto off = ReadScanFromMemory(kOff, "no_extension");
  ASSERT_TRUE(off.ok()) << off.status().ToString();
  EXPECT_EQ(off->format, "off");
  // A '#' comment alone does not make a PCD file: no FIELDS line, so the extension decides.
  auto xyz = ReadScanFromMemory(std::string("# exported\n") + kXyz, "a.xyz");
  ASSERT_TRUE(xyz.ok()) << xyz.status().ToString();
  EXPECT_EQ(xyz->format, "xyz");
}

TEST(ReadScanTest, ABrokenFileIsReportedByTheReaderItWasSentTo) {
  auto ply = ReadScanFromMemory("not a ply header", "broken.ply");
  ASSERT_FALSE(ply.ok());
  EXPECT_EQ(ply.status().message().rfind("ReadPly", 0), 0u) << ply.status().message();
  EXPECT_TRUE(Contains(ply.status(), "broken.ply")) << ply.status().message();
  auto las = ReadScanFromMemory("not a las header", "broken.las");
  ASSERT_FALSE(las.ok());
  EXPECT_EQ(las.status().message().rfind("ReadLas", 0), 0u) << las.status().message();
}

TEST(ReadScanTest, UnsupportedInputsAreNamed) {
  const auto laz = ReadScanFromMemory("anything", "city.laz");
  EXPECT_EQ(laz.status().code(), StatusCode::kUnimplemented);
  EXPECT_EQ(laz.status().message(), "ReadScan: city.laz is LAZ (compressed LAS); decompress it to .las first");
  const auto unknown = ReadScanFromMemory("hello", "notes.doc");
  EXPECT_EQ(unknown.status().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(unknown.status(), "cannot tell the format of notes.doc (supported: .ply .pcd .las")) << unknown.status().message();
  const auto empty = ReadScanFromMemory("", "e.ply");
  EXPECT_EQ(empty.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(empty.status().message(), "ReadScan: e.ply is empty (0 bytes)");
  ReadOptions none;
  none.max_points = 0;
  const auto zero = ReadScanFromMemory(kXyz, "a.xyz", none);
  EXPECT_EQ(zero.status().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(zero.status(), "max_points must be >= 1")) << zero.status().message();
}

TEST(ReadScanTest, AFileReadsAsItsBytesDo) {
  testing::TempDir dir;
  PointCloud c;
  c.origin = Eigen::Vector3d(1000, 2000, 3000);
  for (int i = 0; i < 50; ++i) c.positions.emplace_back(0.1f * i, -0.2f * i, 0.3f);
  ASSERT_TRUE(WritePly(dir.File("c.ply"), c).ok());
  auto from_file = ReadScan(dir.File("c.ply"));
  auto from_memory = ReadScanFromMemory(testing::ReadFile(dir.File("c.ply")), dir.File("c.ply"));
  ASSERT_TRUE(from_file.ok() && from_memory.ok()) << from_file.status().ToString();
  EXPECT_EQ(from_file->format, from_memory->format);
  EXPECT_EQ(from_file->cloud.origin, c.origin);
  EXPECT_EQ(from_file->cloud.positions, from_memory->cloud.positions);
  EXPECT_EQ(from_file->cloud.positions, c.positions);
}

TEST(ReadScanTest, FileErrorsNameThePath) {
  testing::TempDir dir;
  const std::string missing = dir.File("nope.ply");
  EXPECT_EQ(ReadScan(missing).status().message(), "ReadScan: no such file: " + missing);
  EXPECT_EQ(ReadScan(dir.path().string()).status().message(),
            "ReadScan: " + dir.path().string() + " is a directory, not a scan file");
  testing::WriteFile(dir.File("empty.xyz"), "");
  EXPECT_EQ(ReadScan(dir.File("empty.xyz")).status().message(), "ReadScan: " + dir.File("empty.xyz") + " is empty (0 bytes)");
  testing::WriteFile(dir.File("x.weird"), "hello");
  EXPECT_TRUE(Contains(ReadScan(dir.File("x.weird")).status(), "cannot tell the format of " + dir.File("x.weird")));
}

}  // namespace
}  // namespace symscan
