// Mirror search on a facade whose door is the only element left unexplained: under the
// reflection about the door's own axis (one of the facade's mirror planes), the door's halves are
// found as the two instances; a plane half a bay off finds nothing there.
#include "engine/symmetry/mirror_search.h"

#include <cstdio>
#include <array>
#include <map>

#include <gtest/gtest.h>

#include "engine/pipeline/features_pipeline.h"
#include "tests/support/facade_scene.h"
#include "tests/support/glyph_plate.h"
#include "tests/support/scan_features.h"

namespace symscan {
namespace {

TEST(MirrorSearchTest, TheDoorsHalvesAreFoundUnderItsOwnAxis) {
  const testing::FacadeScene scene = testing::GenerateFacadeScene({.points = 500'000, .stations = 3, .seed = 2});
  int door = -1;
  for (std::size_t e = 0; e < scene.elements.size(); ++e)
    if (scene.elements[e].type == testing::FacadeElementType::kDoor) door = static_cast<int>(e);
  ASSERT_GE(door, 0);
  ValidationOptions vo;
  auto scan = testing::ComputeScanFeatures(scene.cloud, {.seed = 3}, vo);
  ASSERT_TRUE(scan.ok()) << scan.status().ToString();
  const FeaturesResult* f = &(*scan)->result;
  const LineFeatures& features = *(*scan)->features;
  const auto& index = (*scan)->index;
  // Everything but the door and the wall within 0.3 m of it is claimed (earlier symmetries
  // explain the windows, and their urshapes' margins the wall between them).
  const auto& d = scene.elements[static_cast<std::size_t>(door)];
  std::vector<int> label(f->cloud.size());
  std::vector<std::int32_t> claimed(f->cloud.size(), -1);
  std::size_t door_points = 0;
  for (std::size_t i = 0; i < label.size(); ++i) {
    label[i] = scene.label[f->input_index[i]];
    const Eigen::Vector3f& q = f->cloud.positions[i];
    const bool near_door = q.x() > d.lo.x() - 0.3 && q.x() < d.hi.x() + 0.3 && q.z() < d.hi.z() + 0.3;
    if (label[i] != door && !(label[i] < 0 && near_door)) claimed[i] = 0;
    door_points += label[i] == door ? 1 : 0;
  }
  const double axis = 0.5 * (d.lo.x() + d.hi.x());
  auto run = [&](double plane) {
    const std::vector<RigidTransform> mirrors = {RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), plane)};
    // More candidates than the default: the door is a small part of the free feature lines.
    return FindMirrorCandidate(*index, claimed, features, mirrors, vo, {.candidates = 64}, 5);
  };
  auto found = run(axis);
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  ASSERT_TRUE(found->best.has_value());
  const ValidatedSymmetry& v = found->best->validated;
  ASSERT_EQ(v.instances.size(), 2u);
  EXPECT_TRUE(v.instances[1].is_reflection());
  std::map<int, std::size_t> on[2];
  std::size_t recalled = 0;
  for (std::size_t i = 0; i < label.size(); ++i) {
    if (v.point_instance[i] < 0) continue;
    ++on[v.point_instance[i]][label[i]];
    recalled += label[i] == door ? 1 : 0;
  }
  const double recall = static_cast<double>(recalled) / door_points;
  std::printf("door axis x = %.3f: urshape %zu voxels, instances %zu and %zu points, door recall %.3f\n", axis,
              v.urshape_voxels, v.instance_points[0], v.instance_points[1], recall);
  EXPECT_GT(recall, 0.7);
  for (int k = 0; k < 2; ++k) EXPECT_GT(on[k][door], on[k][-1] / 4) << "instance " << k << " lies on the door";
  // Half a bay off, the mirror maps the door onto the wall and a window claimed already.
  auto off = run(axis + 1.25);
  ASSERT_TRUE(off.ok()) << off.status().ToString();
  std::size_t off_door = 0;
  if (off->best.has_value())
    for (std::size_t i = 0; i < label.size(); ++i) off_door += off->best->validated.point_instance[i] >= 0 && label[i] == door;
  std::printf("half a bay off: door recall %.3f\n", static_cast<double>(off_door) / door_points);
  EXPECT_LT(off_door, recalled / 2);
  // Nothing claimed, the axes of all six bays: one search returns the best find and the other
  // candidates that validated on points disjoint from it and from each other (each bay's
  // element under its own axis), which validate the same again.
  std::vector<RigidTransform> bays;
  for (int k = -3; k <= 3; ++k) bays.push_back(RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), axis + 2.5 * k));
  auto many = FindMirrorCandidate(*index, {}, features, bays, vo, {}, 5);
  ASSERT_TRUE(many.ok()) << many.status().ToString();
  const std::vector<SeededTransforms>& disjoint = many->disjoint;
  ASSERT_TRUE(many->best.has_value());
  std::printf("all bays free: the best covers %zu points; %zu disjoint runners-up\n", CoveredPoints(many->best->validated),
              disjoint.size());
  ASSERT_GE(disjoint.size(), 1u);
  std::vector<int> owner(label.size(), -1);
  for (std::size_t i = 0; i < label.size(); ++i)
    if (many->best->validated.point_instance[i] >= 0) owner[i] = 0;
  for (std::size_t k = 0; k < disjoint.size(); ++k) {
    auto again = ValidateSymmetry(*index, {}, disjoint[k].reference, disjoint[k].transforms, features.epsilon_res, vo);
    ASSERT_TRUE(again.ok()) << again.status().ToString();
    std::size_t overlap = 0, points = 0;
    for (std::size_t i = 0; i < label.size(); ++i) {
      if (again->point_instance[i] < 0) continue;
      ++points;
      overlap += owner[i] >= 0 ? 1 : 0;
      owner[i] = static_cast<int>(k) + 1;
    }
    EXPECT_GT(points, 0u) << "runner-up " << k;
    EXPECT_EQ(overlap, 0u) << "runner-up " << k;
  }
}

TEST(MirrorSearchTest, VerifiedMirrorsAndBadOptions) {
  const RigidTransform m = RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), 1.0);
  const RigidTransform t = RigidTransform::Translation(Eigen::Vector3d(2, 0, 0));
  const auto mirrors = VerifiedMirrors({{m, 0.9}, {t, 1.0}, {m, 0.2}}, {});
  ASSERT_EQ(mirrors.size(), 1u);
  EXPECT_TRUE(mirrors[0].is_reflection());
  MirrorSearchOptions bad;
  bad.candidates = 0;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
  bad = {};
  bad.min_support = 1.5;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
  bad = {};
  bad.rounds = -1;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
  bad = {};
  bad.mirrors_per_seed = -1;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
  bad = {};
  bad.merge_fraction = 1;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
  bad.merge_fraction = -0.1;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
  bad = {};
  bad.merge_min_contact = 1.5;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
}

// A city block verifies hundreds of mirror planes. Each seed tries only its nearest planes (its
// element's own axis runs through it), so the candidates come from many seeds; with every
// plane per seed, one or two seeds fill them.
TEST(MirrorSearchTest, EachSeedTriesItsNearestPlanes) {
  const auto plate = testing::GenerateGlyphPlate({.seed = 5});
  ValidationOptions vo;
  auto scan = testing::ComputeScanFeatures(plate.cloud, {.seed = 3}, vo);
  ASSERT_TRUE(scan.ok()) << scan.status().ToString();
  const LineFeatures& features = *(*scan)->features;
  const ValidationIndex& index = *(*scan)->index;
  const Bounds b = ComputeBounds(index.cloud.positions);
  // 40 vertical planes across the plate, in a scrambled order.
  std::vector<RigidTransform> mirrors;
  for (int k = 0; k < 40; ++k) {
    const double x = b.min.x() + (b.max.x() - b.min.x()) * ((k * 17) % 40 + 0.5) / 40.0;
    mirrors.push_back(RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), x));
  }
  const double voxel = vo.voxel_size_res * features.epsilon_res;
  auto lands = [&](const RigidTransform& m, const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = m.Apply(p);
    if ((q - p).norm() < 2 * voxel) return false;
    std::vector<Neighbor> nb;
    index.tree.Knn(q.cast<float>(), 1, nb);
    return !nb.empty() && nb[0].second <= voxel * voxel;
  };
  auto seeds_of = [](const std::vector<SeededTransforms>& jobs) {
    std::map<std::array<double, 3>, int> per_seed;
    for (const auto& j : jobs) ++per_seed[{j.reference.x(), j.reference.y(), j.reference.z()}];
    return per_seed;
  };
  auto nearest = MirrorCandidates(index, {}, features, mirrors, vo, {}, 11);
  ASSERT_TRUE(nearest.ok()) << nearest.status().ToString();
  ASSERT_EQ(nearest->size(), 24u);
  for (const auto& [seed, n] : seeds_of(*nearest)) EXPECT_LE(n, 2);
  for (const SeededTransforms& j : *nearest) {
    ASSERT_EQ(j.transforms.size(), 1u);
    const double moved = (j.transforms[0].Apply(j.reference) - j.reference).norm();
    int nearer = 0;  // planes nearer the seed that also land on the scan
    for (const RigidTransform& m : mirrors)
      nearer += lands(m, j.reference) && (m.Apply(j.reference) - j.reference).norm() < moved ? 1 : 0;
    EXPECT_LE(nearer, 1);
    EXPECT_TRUE(lands(j.transforms[0], j.reference));
  }
  MirrorSearchOptions every;
  every.mirrors_per_seed = 0;
  auto all = MirrorCandidates(index, {}, features, mirrors, vo, every, 11);
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  ASSERT_EQ(all->size(), 24u);
  std::printf("24 candidates from %zu seeds (2 nearest planes each), from %zu seeds (every plane)\n",
              seeds_of(*nearest).size(), seeds_of(*all).size());
  EXPECT_GE(seeds_of(*nearest).size(), 12u);
  EXPECT_LT(seeds_of(*all).size(), seeds_of(*nearest).size());
  // A claims vector of the wrong size is refused.
  EXPECT_EQ(MirrorCandidates(index, std::vector<std::int32_t>(3, -1), features, mirrors, vo, {}, 11).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
