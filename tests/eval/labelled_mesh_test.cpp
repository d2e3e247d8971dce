#include "tests/eval/labelled_mesh.h"

#include <gtest/gtest.h>

namespace symscan::eval {
namespace {

// Signed volume of a closed mesh (divergence theorem): positive iff faces wind outwards.
double SignedVolume(const TriangleMesh& m) {
  double v = 0;
  for (const auto& f : m.faces) {
    v += m.vertices[f[0]].cast<double>().dot(m.vertices[f[1]].cast<double>().cross(m.vertices[f[2]].cast<double>()));
  }
  return v / 6.0;
}

TEST(LabelledMeshTest, BoxIsClosedAndOutwardUnderRotationsAndReflections) {
  const RigidTransform rotate = RigidTransform::Orthonormalized(
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(), Eigen::Vector3d(1, -2, 0.5));
  const RigidTransform mirror = RigidTransform::PlaneReflection(Eigen::Vector3d(0, 1, 0), 0.3) * rotate;
  for (const RigidTransform& t : {RigidTransform(), rotate, mirror}) {
    LabelledMesh m;
    m.AddBox({0, 0, 0}, {1, 2, 3}, t, -1);
    EXPECT_EQ(m.mesh.faces.size(), 12u);
    EXPECT_NEAR(SignedVolume(m.mesh), 6.0, 1e-4);
  }
}

TEST(LabelledMeshTest, CylinderAndPrismVolumes) {
  LabelledMesh m;
  m.AddCylinder(0.5, 0, 2, 256, RigidTransform(), 0);
  EXPECT_NEAR(SignedVolume(m.mesh), 3.14159265 * 0.25 * 2, 1e-3);
}

TEST(LabelledMeshTest, PanelWithOpeningsHasTheOpeningsArea) {
  LabelledMesh m;
  m.AddPanelWithOpenings(0, 0, 10, 5, {{1, 1, 2, 3}, {4, 1, 6, 2}}, RigidTransform(), -1);
  double area = 0;
  for (std::size_t f = 0; f < m.mesh.faces.size(); ++f) {
    const Eigen::Vector3f n = m.mesh.FaceNormalScaled(f);
    area += 0.5 * n.norm();
    EXPECT_GT(n.z(), 0);  // faces +z
  }
  EXPECT_NEAR(area, 50 - 2 - 2, 1e-4);
}

TEST(LabelledMeshTest, PlateHoleRemovesTheDisc) {
  LabelledMesh m;
  m.AddPlateWithHoles(-1, -1, 1, 1, 0.02, {{0.3, 0.2, 0.05}}, 0.16, RigidTransform(), -1);
  double top = 0;
  for (std::size_t f = 0; f < m.mesh.faces.size(); ++f) {
    const Eigen::Vector3f n = m.mesh.FaceNormalScaled(f);
    if (n.z() > 0) top += 0.5 * n.norm();
    EXPECT_GE(n.z(), -1e-6);  // no face points down: the plate has no bottom
  }
  // A 48-gon inscribed in the circle: area 0.5 * 48 * r^2 sin(2 pi / 48).
  EXPECT_NEAR(top, 4.0 - 0.5 * 48 * 0.0025 * std::sin(2 * 3.14159265 / 48), 1e-4);
}

TEST(LabelledMeshTest, PixelGlyphTopAreaAndLabels) {
  LabelledMesh m;
  const int type = m.AddType("L");
  const int e = m.AddElement(type, RigidTransform());
  m.AddPixelGlyph({"#..", "#..", "###"}, 0.1, 0.05, RigidTransform(), e);
  double top = 0;
  for (std::size_t f = 0; f < m.mesh.faces.size(); ++f) {
    EXPECT_EQ(m.face_element[f], e);
    const Eigen::Vector3f n = m.mesh.FaceNormalScaled(f);
    if (n.z() > 0.5 * n.norm()) top += 0.5 * n.norm();
  }
  EXPECT_NEAR(top, 5 * 0.01, 1e-5);
  // Walls: the outline of the L is 12 cell edges long.
  EXPECT_EQ(m.mesh.faces.size(), 2u * (5 + 12));
}

}  // namespace
}  // namespace symscan::eval
