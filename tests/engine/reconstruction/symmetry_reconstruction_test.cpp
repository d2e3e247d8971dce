// Symmetry-enhanced reconstruction (thesis 4.6): the hole cut into one glyph copy is filled
// from the other copies, and outliers seen in too few instances are removed.
#include "engine/reconstruction/symmetry_reconstruction.h"

#include <gtest/gtest.h>

#include "engine/symmetry/geometric_validation.h"
#include "tests/support/glyph_plate.h"

namespace symscan {
namespace {

TEST(SymmetryReconstructionTest, FillsTheHoleFromTheOtherCopiesAndDropsOutliers) {
  auto plate = testing::GenerateGlyphPlate({.copies_per_type = 4, .mirrored_per_type = 1, .holes = 1, .seed = 5});
  std::vector<int> copies;
  int holed = -1;
  for (std::size_t g = 0; g < plate.instances.size(); ++g) {
    if (plate.instances[g].type != 0) continue;
    copies.push_back(static_cast<int>(g));
    if (plate.instances[g].has_hole) holed = static_cast<int>(g);
  }
  ASSERT_GE(holed, 0);
  // One stray point floating above the first copy: present in a single instance only.
  const Eigen::Vector3d stray = plate.instances[copies[0]].transform.Apply(Eigen::Vector3d(0.2, 0.05, 0.15));
  plate.cloud.positions.push_back(stray.cast<float>());
  plate.cloud.normals.push_back(Eigen::Vector3f::UnitZ());
  KdTree tree(plate.cloud.positions);
  std::vector<RigidTransform> t;
  const RigidTransform inv0 = plate.instances[copies[0]].transform.Inverse();
  for (std::size_t i = 1; i < copies.size(); ++i) t.push_back(plate.instances[copies[i]].transform * inv0);
  auto v = ValidateSymmetry(plate.cloud, tree, {}, plate.instances[copies[0]].transform.Apply(Eigen::Vector3d(0, 0, 0.12)), t,
                            0.009, {});
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  SymmetryDetection d;
  d.point_symmetry.assign(plate.cloud.size(), -1);
  d.point_instance = v->point_instance.Dense();
  for (std::size_t p = 0; p < plate.cloud.size(); ++p)
    if (v->point_instance[p] >= 0) d.point_symmetry[p] = 0;
  DetectedSymmetry s;
  s.instances = v->instances;
  d.symmetries.push_back(s);
  auto rec = ReconstructBySymmetry(plate.cloud, d, 0.009);
  ASSERT_TRUE(rec.ok()) << rec.status().ToString();
  // Points on the holed copy's top face inside the hole disk (radius 0.12 x size).
  const RigidTransform to_local = plate.instances[holed].transform.Inverse();
  auto in_hole = [&](const PointCloud& c) {
    std::size_t n = 0;
    for (const auto& p : c.positions) {
      const Eigen::Vector3d q = to_local.Apply(p.cast<double>());
      n += (q.head<2>().norm() < 0.1 && std::fabs(q.z() - 0.12) < 0.01) ? 1 : 0;
    }
    return n;
  };
  EXPECT_EQ(in_hole(plate.cloud), 0u);
  EXPECT_GT(in_hole(*rec), 200u);
  // The stray point is gone (and nothing replaced it).
  double nearest = 1e9;
  for (const auto& p : rec->positions) nearest = std::min(nearest, (p.cast<double>() - stray).norm());
  EXPECT_GT(nearest, 0.02);
}

}  // namespace
}  // namespace symscan
