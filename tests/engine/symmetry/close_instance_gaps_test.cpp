#include "engine/symmetry/close_instance_gaps.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "engine/symmetry/geometric_validation.h"
#include "tests/support/facade_scene.h"
#include "tests/support/scan_features.h"

namespace symscan {
namespace {

// Windows validated under their true translations, then a band half a voxel wide cut out of
// every instance along its window's axis, as validation leaves where growth stops a voxel short
// (a window meeting its mirror image, two tile-like symmetries meeting inside one window): gap
// closing labels most of the band again from its two sides, each point with the instance it was cut
// from, without reaching into another window.
TEST(CloseInstanceGapsTest, ClosesABandCutThroughEveryInstance) {
  const testing::FacadeScene scene =
      testing::GenerateFacadeScene({.points = 400'000, .floors = 2, .windows_per_floor = 2, .second_type = false,
                                    .balcony_fraction = 0, .cornice = false, .trees = 0, .stations = 3, .seed = 3});
  auto scan = testing::ComputeScanFeatures(scene.cloud, {.seed = 1});
  ASSERT_TRUE(scan.ok()) << scan.status().ToString();
  const PointCloud& cloud = (*scan)->result.cloud;
  ASSERT_TRUE(cloud.has_normals());
  const double epsilon_res = (*scan)->result.epsilon_res.value;
  std::vector<int> windows;
  for (std::size_t e = 0; e < scene.elements.size(); ++e)
    if (scene.elements[e].type == testing::FacadeElementType::kWindow) windows.push_back(static_cast<int>(e));
  ASSERT_EQ(windows.size(), 4u);
  std::vector<RigidTransform> transforms;
  for (std::size_t i = 1; i < windows.size(); ++i)
    transforms.push_back(RigidTransform::Translation(scene.elements[windows[i]].offset - scene.elements[windows[0]].offset));
  const testing::FacadeElement& w0 = scene.elements[windows[0]];
  const Eigen::Vector3d reference(0.5 * (w0.lo.x() + w0.hi.x()) - 0.64, -0.03, w0.hi.z() - 0.04);
  ValidationOptions vo;
  vo.noise = (*scan)->result.sampling.noise;
  auto v = ValidateSymmetry(*(*scan)->index, {}, reference, transforms, epsilon_res, vo);
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  ASSERT_EQ(v->instances.size(), 4u);
  const double voxel = vo.voxel_size_res * epsilon_res;
  auto label = [&](std::size_t p) { return scene.label[(*scan)->result.input_index[p]]; };
  auto axis = [&](int element) {
    const auto& e = scene.elements[static_cast<std::size_t>(element)];
    return 0.5 * (e.lo.x() + e.hi.x());
  };
  // The cut.
  std::vector<std::int32_t> instance = v->point_instance.Dense(), symmetry(cloud.size(), -1);
  std::vector<std::size_t> counts = v->instance_points;
  std::vector<char> cut(cloud.size(), 0);
  std::size_t band = 0;
  for (std::size_t p = 0; p < cloud.size(); ++p) {
    if (instance[p] < 0 || label(p) < 0 || std::fabs(cloud.positions[p].x() - axis(label(p))) > 0.25 * voxel) continue;
    cut[p] = 1;
    --counts[static_cast<std::size_t>(instance[p])];
    instance[p] = -1;
    ++band;
  }
  for (std::size_t p = 0; p < cloud.size(); ++p) symmetry[p] = instance[p] >= 0 ? 0 : -1;
  std::vector<std::uint32_t> urshape;
  for (std::uint32_t p : v->urshape_points)
    if (!cut[p]) urshape.push_back(p);
  std::vector<RigidTransform> instances = v->instances;
  const std::vector<std::int32_t> before = instance;
  auto closed = CloseInstanceGaps(cloud, voxel, epsilon_res, {}, {{&instances, &urshape}}, symmetry, instance);
  ASSERT_TRUE(closed.ok()) << closed.status().ToString();
  const GapClosingStats& stats = closed->stats;
  EXPECT_EQ(closed->joins.size(), stats.added);
  // Each join is one free point, in ascending order, onto an instance of the one symmetry; the
  // joins are applied as DetectSymmetries does.
  for (std::size_t k = 0; k < closed->joins.size(); ++k) {
    const GapJoin& j = closed->joins[k];
    ASSERT_TRUE(k == 0 || closed->joins[k - 1].point < j.point);
    ASSERT_EQ(symmetry[j.point], -1);
    ASSERT_EQ(j.symmetry, 0);
    ASSERT_TRUE(j.instance >= 0 && static_cast<std::size_t>(j.instance) < instances.size());
    symmetry[j.point] = j.symmetry;
    instance[j.point] = j.instance;
    ++counts[static_cast<std::size_t>(j.instance)];
    if (j.instance == 0) urshape.push_back(j.point);
  }
  std::sort(urshape.begin(), urshape.end());
  std::size_t restored = 0, same = 0, other_elements = 0;
  for (std::size_t p = 0; p < cloud.size(); ++p) {
    if (before[p] >= 0 || instance[p] < 0) continue;
    if (cut[p]) {
      ++restored;
      same += instance[p] == v->point_instance[p];
    } else if (label(p) >= 0 && v->point_instance[p] < 0) {
      // A window point validation had not labelled: it must be on the window of its instance.
      const Eigen::Vector3d image = v->instances[static_cast<std::size_t>(instance[p])].Apply(reference);
      const auto& e = scene.elements[static_cast<std::size_t>(label(p))];
      other_elements += image.x() < e.lo.x() - 1 || image.x() > e.hi.x() + 1 || image.z() < e.lo.z() - 1 || image.z() > e.hi.z() + 1;
    }
  }
  std::printf("%zu urshape voxels; band of %zu points cut; %zu of %zu candidate points joined: %zu of the band (%zu to their "
              "own instance), %zu window points joined another window's instance\n",
              v->urshape_voxels, band, stats.added, stats.candidates, restored, same, other_elements);
  ASSERT_GT(band, 1000u);
  // The rest sit at creases (a frame's edge crossing the band), where the nearest urshape point
  // lies on the other face and the surface test refuses them (1,672 of 2,120).
  EXPECT_GT(restored, 0.75 * static_cast<double>(band));
  EXPECT_EQ(same, restored);
  EXPECT_EQ(other_elements, 0u);
  // The counts and the urshape's points follow the labels.
  std::vector<std::size_t> recount(instances.size(), 0);
  std::size_t in_urshape = 0;
  for (std::size_t p = 0; p < cloud.size(); ++p) {
    if (instance[p] >= 0) ++recount[static_cast<std::size_t>(instance[p])];
    in_urshape += instance[p] == 0;
  }
  EXPECT_EQ(recount, counts);
  EXPECT_EQ(urshape.size(), in_urshape);
  EXPECT_TRUE(std::is_sorted(urshape.begin(), urshape.end()));
}

TEST(CloseInstanceGapsTest, BadArguments) {
  PointCloud cloud;
  cloud.positions = {{0, 0, 0}, {1, 0, 0}};
  std::vector<std::int32_t> s(2, -1), i(2, -1);
  std::vector<RigidTransform> instances(2);
  std::vector<std::uint32_t> urshape;
  EXPECT_EQ(CloseInstanceGaps(cloud, 0.1, 0.01, {.reach_voxels = -1}, {}, s, i).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(CloseInstanceGaps(cloud, 0, 0.01, {}, {}, s, i).status().code(), StatusCode::kInvalidArgument);
  std::vector<std::int32_t> short_labels(1, -1);
  EXPECT_EQ(CloseInstanceGaps(cloud, 0.1, 0.01, {}, {}, short_labels, i).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(CloseInstanceGaps(cloud, 0.1, 0.01, {}, {{&instances, nullptr}}, s, i).status().code(),
            StatusCode::kInvalidArgument);
  // Nothing labelled: nothing to close.
  auto none = CloseInstanceGaps(cloud, 0.1, 0.01, {}, {{&instances, &urshape}}, s, i);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->stats.added, 0u);
  EXPECT_TRUE(none->joins.empty());
}

}  // namespace
}  // namespace symscan
