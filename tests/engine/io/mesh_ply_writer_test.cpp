#include "engine/io/mesh_ply_writer.h"

#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "engine/io/read_scan.h"

namespace symscan {
namespace {

TriangleMesh Square() {
  TriangleMesh m;
  m.origin = Eigen::Vector3d(1000, 2000, 30);
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

std::string Header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  const std::string all = s.str();
  return all.substr(0, all.find("end_header"));
}

TEST(MeshPlyWriterTest, FacesAndPropertiesRoundTripInAbsoluteCoordinates) {
  const std::string path = ::testing::TempDir() + "/square_mesh.ply";
  const TriangleMesh m = Square();
  ASSERT_TRUE(WriteMeshPly(path, {.mesh = &m, .face_properties = {{"nonterminal", {4, 7}}}}).ok());
  const std::string header = Header(path);
  EXPECT_NE(header.find("element face 2"), std::string::npos);
  EXPECT_NE(header.find("property int nonterminal"), std::string::npos);
  EXPECT_NE(header.find("property double x"), std::string::npos);
  auto back = ReadScan(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_TRUE(back->mesh.has_value());
  ASSERT_EQ(back->mesh->faces.size(), 2u);
  const Eigen::Vector3d corner = back->mesh->origin + back->mesh->vertices[back->mesh->faces[0][2]].cast<double>();
  EXPECT_TRUE(corner.isApprox(Eigen::Vector3d(1001, 2001, 30), 1e-9)) << corner.transpose();
}

TEST(MeshPlyWriterTest, SegmentsAreEdgeElements) {
  const std::string path = ::testing::TempDir() + "/segments.ply";
  MeshPlyContent c;
  c.origin = Eigen::Vector3d(5, 0, 0);
  c.segments = {{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)}, {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, 1, 0)}};
  c.segment_properties = {{"site", {3, 3}}};
  ASSERT_TRUE(WriteMeshPly(path, c).ok());
  const std::string header = Header(path);
  EXPECT_NE(header.find("element vertex 4"), std::string::npos);
  EXPECT_NE(header.find("element edge 2"), std::string::npos);
  EXPECT_EQ(header.find("element face"), std::string::npos);
  auto back = ReadScan(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->cloud.size(), 4u);
  EXPECT_NEAR(back->cloud.origin.x() + back->cloud.positions[1].x(), 6.0, 1e-6);
}

TEST(MeshPlyWriterTest, WrongLengthsAndBadFacesAreRefused) {
  const TriangleMesh m = Square();
  auto s = WriteMeshPly(::testing::TempDir() + "/bad.ply", {.mesh = &m, .face_properties = {{"nonterminal", {1}}}});
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("nonterminal"), std::string::npos);
  TriangleMesh broken = Square();
  broken.faces[1][2] = 9;
  EXPECT_EQ(WriteMeshPly(::testing::TempDir() + "/bad2.ply", {.mesh = &broken}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteMeshPly("/nonexistent-dir/x.ply", {.mesh = &m}).code(), StatusCode::kInternal);
}

}  // namespace
}  // namespace symscan
