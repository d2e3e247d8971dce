#include "tests/eval/mesh_copies.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "tests/eval/triangle_bvh.h"

namespace symscan::eval {
namespace {

RigidTransform Rotation(double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  return RigidTransform::Orthonormalized(Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(), t);
}

// A tetrahedron with six different edge lengths: no symmetry of its own, and its mirror image
// is no rotation of it.
void AddTetrahedron(LabelledMesh& m, double scale, const RigidTransform& t) {
  const Eigen::Vector3d a(0, 0, 0), b = scale * Eigen::Vector3d(2, 0, 0), c = scale * Eigen::Vector3d(0.3, 1.2, 0),
                        d = scale * Eigen::Vector3d(0.5, 0.4, 1.5);
  m.AddTriangle(a, c, b, t, -1);
  m.AddTriangle(a, b, d, t, -1);
  m.AddTriangle(b, c, d, t, -1);
  m.AddTriangle(c, a, d, t, -1);
}

struct Scene {
  LabelledMesh mesh;
  std::vector<std::size_t> tetrahedra, cylinders, cubes, odd;  // first face of each part
};

// Builder parts do not share vertices, so every part is one component only once welded.
Scene BuildScene() {
  Scene s;
  LabelledMesh& m = s.mesh;
  const auto mark = [&](std::vector<std::size_t>& v) { v.push_back(m.mesh.faces.size()); };
  mark(s.tetrahedra);
  AddTetrahedron(m, 1.0, RigidTransform());
  mark(s.tetrahedra);
  AddTetrahedron(m, 1.0, Rotation(0.9, {1, 2, 3}, {5, 0, 0}));
  mark(s.tetrahedra);
  AddTetrahedron(m, 1.0, RigidTransform::PlaneReflection({1, 0, 0}, 9) * Rotation(-2.1, {0, 1, 1}, {0, 4, 1}));
  // Scaled by 3 %: not a copy.
  mark(s.odd);
  AddTetrahedron(m, 1.03, Rotation(0.4, {0, 0, 1}, {0, -5, 0}));
  // PCA cannot fix these frames: a 24-sided cylinder (two equal eigenvalues) and a cube
  // (three).
  mark(s.cylinders);
  m.AddCylinder(0.4, 0, 1.5, 24, Rotation(0.3, {1, 0, 0}, {0, 10, 0}), -1);
  mark(s.cylinders);
  m.AddCylinder(0.4, 0, 1.5, 24, Rotation(1.7, {2, -1, 0.5}, {4, 10, 2}), -1);
  mark(s.cubes);
  m.AddBox({0, 0, 0}, {1, 1, 1}, Rotation(0.7, {1, 1, 0}, {-6, 0, 0}), -1);
  mark(s.cubes);
  m.AddBox({0, 0, 0}, {1, 1, 1}, RigidTransform::PlaneReflection({0, 0, 1}, 1) * Rotation(2.5, {0, 1, 3}, {-6, 4, 0}),
           -1);
  mark(s.cubes);
  m.AddBox({0, 0, 0}, {1, 1, 1}, Rotation(-1.2, {3, 1, 1}, {-6, 8, 1}), -1);
  mark(s.odd);
  m.AddBox({0, 0, 0}, {1, 1, 1.2}, Rotation(0.2, {0, 1, 0}, {-10, 0, 0}), -1);
  return s;
}

TEST(MeshCopiesTest, GroupsRigidCopiesReflectionsIncludedAndLeavesTheRestBackground) {
  const Scene s = BuildScene();
  auto r = FindMeshCopies(s.mesh.mesh);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->components, 10u);
  ASSERT_EQ(r->labelled.type_names.size(), 3u);
  ASSERT_EQ(r->labelled.elements.size(), 8u);
  ASSERT_EQ(r->labelled.face_element.size(), s.mesh.mesh.faces.size());
  for (const std::size_t f : s.odd) EXPECT_EQ(r->labelled.face_element[f], -1);
  for (const auto* parts : {&s.tetrahedra, &s.cylinders, &s.cubes}) {
    std::set<int> elements, types;
    for (const std::size_t f : *parts) {
      const int e = r->labelled.face_element[f];
      ASSERT_GE(e, 0);
      elements.insert(e);
      types.insert(r->labelled.elements[static_cast<std::size_t>(e)].type);
    }
    EXPECT_EQ(elements.size(), parts->size());
    EXPECT_EQ(types.size(), 1u);
  }
  // Every face of a part carries its part's element.
  std::vector<std::size_t> starts;
  for (const auto* parts : {&s.tetrahedra, &s.cylinders, &s.cubes, &s.odd}) starts.insert(starts.end(), parts->begin(), parts->end());
  std::sort(starts.begin(), starts.end());
  starts.push_back(s.mesh.mesh.faces.size());
  for (std::size_t k = 0; k + 1 < starts.size(); ++k) {
    for (std::size_t f = starts[k]; f < starts[k + 1]; ++f) {
      EXPECT_EQ(r->labelled.face_element[f], r->labelled.face_element[starts[k]]) << "face " << f;
    }
  }
}

TEST(MeshCopiesTest, PlacementsMapEachCopyOntoTheOthers) {
  const Scene s = BuildScene();
  auto r = FindMeshCopies(s.mesh.mesh);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const LabelledMesh& lm = r->labelled;
  const TriangleBvh bvh(lm.mesh);
  std::size_t checked = 0;
  for (std::size_t i = 0; i < lm.elements.size(); ++i) {
    for (std::size_t j = 0; j < lm.elements.size(); ++j) {
      if (i == j || lm.elements[i].type != lm.elements[j].type) continue;
      const RigidTransform map = lm.elements[j].placement * lm.elements[i].placement.Inverse();
      for (std::size_t f = 0; f < lm.mesh.faces.size(); ++f) {
        if (lm.face_element[f] != static_cast<int>(i)) continue;
        for (const std::uint32_t v : lm.mesh.faces[f]) {
          const auto hit = bvh.Closest(map.Apply(lm.mesh.vertices[v].cast<double>()), 1e-4);
          ASSERT_TRUE(hit.has_value()) << "element " << i << " -> " << j;
          EXPECT_EQ(lm.face_element[hit->face], static_cast<int>(j));
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 0u);
  // The tetrahedron is chiral: only a reflection carries it onto its mirrored copy.
  const auto element_of = [&](std::size_t face) { return static_cast<std::size_t>(lm.face_element[face]); };
  const auto relative = [&](std::size_t a, std::size_t b) {
    return lm.elements[element_of(b)].placement * lm.elements[element_of(a)].placement.Inverse();
  };
  EXPECT_FALSE(relative(s.tetrahedra[0], s.tetrahedra[1]).is_reflection());
  EXPECT_TRUE(relative(s.tetrahedra[0], s.tetrahedra[2]).is_reflection());
  EXPECT_TRUE(relative(s.tetrahedra[1], s.tetrahedra[2]).is_reflection());
}

TEST(MeshCopiesTest, WeldToleranceDecidesWhatIsConnected) {
  // Two boxes meeting face to face are one component once welded; a gap of 1e-3 of the
  // diagonal keeps them apart with the default tolerance but not with a coarser one.
  LabelledMesh m;
  m.AddBox({0, 0, 0}, {1, 1, 1}, RigidTransform(), -1);
  m.AddBox({1, 0, 0}, {2, 1, 1}, RigidTransform(), -1);
  m.AddBox({2.003, 0, 0}, {3.003, 1, 1}, RigidTransform(), -1);
  auto fine = FindMeshCopies(m.mesh);
  ASSERT_TRUE(fine.ok());
  EXPECT_EQ(fine->components, 2u);
  EXPECT_TRUE(fine->labelled.elements.empty());  // a 1x1x2 block and a cube: no copies
  auto coarse = FindMeshCopies(m.mesh, {.weld_tolerance = 0.002});
  ASSERT_TRUE(coarse.ok());
  EXPECT_EQ(coarse->components, 1u);
}

TEST(MeshCopiesTest, RejectsBadInput) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.faces = {{0, 1, 3}};
  EXPECT_FALSE(FindMeshCopies(m).ok());
  m.faces = {{0, 1, 2}};
  EXPECT_FALSE(FindMeshCopies(m, {.weld_tolerance = 0}).ok());
  auto one = FindMeshCopies(m);
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(one->components, 1u);
  EXPECT_TRUE(one->labelled.elements.empty());
}

}  // namespace
}  // namespace symscan::eval
