// Lattice search: the ground-floor windows of a facade, whose scan from head height shows too
// few feature lines to form bases, are found under the bay step of the windows above them.
#include "engine/symmetry/lattice_search.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <memory>

#include <gtest/gtest.h>

#include "engine/preprocess/estimate_normals.h"
#include "tests/support/facade_scene.h"

namespace symscan {
namespace {

constexpr double kEpsilonRes = 0.0138;  // the pipeline's estimate on these facades

// Line features made of the given samples alone (no graph, no bases) and the validation index
// over the scan, as the lattice search gets them.
struct LatticeInputs {
  LatticeInputs(std::vector<LineSample> s, const PointCloud& cloud, const KdTree& tree)
      : samples(std::move(s)), features{samples, graph, bases, kEpsilonRes, 6 * kEpsilonRes, 20} {
    if (auto r = BuildValidationIndex(cloud, tree, validation, kEpsilonRes, 18); r.ok()) index = std::move(r).value();
  }
  std::vector<LineSample> samples;
  FeatureGraph graph;
  std::vector<Base> bases;
  const LineFeatures features;
  const ValidationOptions validation;
  std::unique_ptr<ValidationIndex> index;
};

TEST(LatticeSearchTest, GroundFloorWindowsFollowTheBayStep) {
  const testing::FacadeOptions fo{.points = 1'000'000, .stations = 3, .seed = 2};
  const testing::FacadeScene scene = testing::GenerateFacadeScene(fo);
  const KdTree tree(scene.cloud.positions);
  std::vector<int> ground;
  for (std::size_t e = 0; e < scene.elements.size(); ++e)
    if (scene.elements[e].type == testing::FacadeElementType::kGroundWindow) ground.push_back(static_cast<int>(e));
  ASSERT_GE(ground.size(), 4u);
  // An earlier symmetry owns the upper floors (their windows and the wall between them).
  const double first_floor = fo.floor_height;
  std::vector<std::int32_t> claimed(scene.cloud.size(), -1);
  for (std::size_t p = 0; p < claimed.size(); ++p)
    if (scene.cloud.positions[p].z() > first_floor + 0.2) claimed[p] = 0;
  // One unclaimed feature-line sample: the top-left corner of the first ground window.
  const testing::FacadeElement& g0 = scene.elements[ground[0]];
  std::vector<LineSample> samples(1);
  samples[0].position = Eigen::Vector3f(static_cast<float>(g0.lo.x() + 0.05), 0.0f, static_cast<float>(g0.hi.z() - 0.05));
  const LatticeInputs in(std::move(samples), scene.cloud, tree);
  ASSERT_NE(in.index, nullptr);
  const std::vector<RigidTransform> steps = {RigidTransform::Translation({fo.bay_width, 0, 0}),
                                             RigidTransform::Translation({-fo.bay_width, 0, 0})};
  auto found = FindLatticeCandidate(*in.index, claimed, in.features, steps, in.validation, {}, 7);
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  ASSERT_TRUE(found->best.has_value());
  const ValidatedSymmetry& v = found->best->validated;
  // Each ground window's points labelled with one instance (its majority), over all of them.
  std::size_t points = 0, recalled = 0, on_upper = 0;
  for (int e : ground) {
    std::vector<std::size_t> count(v.instances.size(), 0);
    std::size_t n = 0;
    for (std::size_t p = 0; p < scene.cloud.size(); ++p) {
      if (scene.label[p] != e) continue;
      ++n;
      if (v.point_instance[p] >= 0) ++count[static_cast<std::size_t>(v.point_instance[p])];
    }
    points += n;
    recalled += *std::max_element(count.begin(), count.end());
  }
  for (std::size_t p = 0; p < claimed.size(); ++p) on_upper += claimed[p] >= 0 && v.point_instance[p] >= 0;
  const double recall = static_cast<double>(recalled) / static_cast<double>(points);
  std::printf("lattice search: %zu instances, urshape %zu voxels; ground-window recall %.3f over %zu windows\n",
              v.instances.size(), v.urshape_voxels, recall, ground.size());
  EXPECT_GE(v.instances.size(), ground.size() - 1);  // the door's bay may or may not join
  EXPECT_GE(recall, 0.7);
  EXPECT_EQ(on_upper, 0u);
  for (const auto& t : v.instances) {
    EXPECT_FALSE(t.is_reflection());
    EXPECT_LT(std::fabs(t.translation().x() / fo.bay_width - std::round(t.translation().x() / fo.bay_width)), 1e-9);
  }
}

// A step 1 cm off (the mean of measured steps is a little off; k x step is k cm off): with
// normals, the winner's instances are aligned on the scan and land within a few mm of k bays.
TEST(LatticeSearchTest, InstancesOfAnOffStepAreAlignedOnTheScan) {
  const testing::FacadeOptions fo{.points = 1'000'000, .stations = 3, .seed = 2};
  testing::FacadeScene scene = testing::GenerateFacadeScene(fo);
  const KdTree tree(scene.cloud.positions);
  auto normals = EstimateNormals(scene.cloud, tree, {.k_neighbors = 16, .sigma = 0.02});
  ASSERT_TRUE(normals.ok());
  scene.cloud.normals = *normals;
  const Eigen::Vector3d viewpoint(0.5 * fo.bay_width * fo.windows_per_floor, -10, 1.7);  // in front of the wall (-y)
  for (std::size_t p = 0; p < scene.cloud.size(); ++p)  // towards the viewpoint
    if (scene.cloud.normals[p].cast<double>().dot(viewpoint - scene.cloud.positions[p].cast<double>()) < 0)
      scene.cloud.normals[p] = -scene.cloud.normals[p];
  std::vector<std::int32_t> claimed(scene.cloud.size(), -1);
  for (std::size_t p = 0; p < claimed.size(); ++p)
    if (scene.cloud.positions[p].z() > fo.floor_height + 0.2) claimed[p] = 0;
  const testing::FacadeElement* g0 = nullptr;
  for (const auto& e : scene.elements)
    if (e.type == testing::FacadeElementType::kGroundWindow && !g0) g0 = &e;
  ASSERT_NE(g0, nullptr);
  std::vector<LineSample> samples(1);
  samples[0].position = Eigen::Vector3f(static_cast<float>(g0->lo.x() + 0.05), 0.0f, static_cast<float>(g0->hi.z() - 0.05));
  const LatticeInputs in(std::move(samples), scene.cloud, tree);
  ASSERT_NE(in.index, nullptr);
  const std::vector<RigidTransform> steps = {RigidTransform::Translation({fo.bay_width + 0.01, 0, 0})};
  for (int iterations : {8, 0}) {
    auto found = FindLatticeCandidate(*in.index, claimed, in.features, steps, in.validation,
                                      {.scan_alignment_iterations = iterations}, 7);
    ASSERT_TRUE(found.ok()) << found.status().ToString();
    ASSERT_TRUE(found->best.has_value());
    const auto& instances = found->best->validated.instances;
    const Eigen::Vector3d at = found->best->reference;
    std::vector<double> errors;  // where the reference lands, from a whole number of bays
    for (std::size_t i = 1; i < instances.size(); ++i) {
      const double k = std::round(instances[i].translation().x() / fo.bay_width);
      if (std::fabs(k) >= 2) errors.push_back((instances[i].Apply(at) - at - Eigen::Vector3d(k * fo.bay_width, 0, 0)).norm());
    }
    ASSERT_GE(errors.size(), 2u) << iterations << " iterations";
    std::sort(errors.begin(), errors.end());
    const double median = errors[errors.size() / 2];
    std::printf("lattice instances 2+ bays away, %d alignment iterations: median offset from k bays %.4f m over %zu\n",
                iterations, median, errors.size());
    if (iterations > 0) {
      EXPECT_LT(median, 0.006);
    } else {
      EXPECT_GT(median, 0.015);
    }
  }
  EXPECT_FALSE(LatticeSearchOptions{.scan_alignment_iterations = -1}.Validate().ok());
}

// Two rows of windows left unclaimed, one seed on each: the search keeps the better row and
// returns the other as a disjoint runner-up, which validates again once the first is claimed.
TEST(LatticeSearchTest, ADisjointRunnerUpIsTheOtherRow) {
  const testing::FacadeOptions fo{.points = 1'000'000, .stations = 3, .seed = 2};
  const testing::FacadeScene scene = testing::GenerateFacadeScene(fo);
  const KdTree tree(scene.cloud.positions);
  std::vector<char> in_row(scene.elements.size(), 0);  // 1 = ground windows, 2 = third-floor windows
  const testing::FacadeElement *ground = nullptr, *third = nullptr;
  for (std::size_t e = 0; e < scene.elements.size(); ++e) {
    const testing::FacadeElement& el = scene.elements[e];
    if (el.type == testing::FacadeElementType::kGroundWindow) {
      in_row[e] = 1;
      if (!ground) ground = &el;
    } else if (el.type == testing::FacadeElementType::kWindow && el.lo.z() > 2 * fo.floor_height &&
               el.lo.z() < 3 * fo.floor_height) {
      in_row[e] = 2;
      if (!third) third = &el;
    }
  }
  ASSERT_TRUE(ground && third);
  // Everything but the two rows' windows is owned by an earlier symmetry.
  std::vector<std::int32_t> claimed(scene.cloud.size(), 0);
  for (std::size_t p = 0; p < claimed.size(); ++p)
    if (scene.label[p] >= 0 && in_row[static_cast<std::size_t>(scene.label[p])]) claimed[p] = -1;
  // One feature-line sample per row: the scan point of its first window nearest the top-left
  // corner.
  std::vector<LineSample> samples(2);
  for (int i = 0; i < 2; ++i) {
    const testing::FacadeElement& el = i == 0 ? *ground : *third;
    const auto e = static_cast<std::int32_t>(&el - scene.elements.data());
    double best = 1e30;
    for (std::size_t p = 0; p < scene.cloud.size(); ++p) {
      if (scene.label[p] != e) continue;
      const Eigen::Vector3f& x = scene.cloud.positions[p];
      const double d = (x.x() - el.lo.x()) + (el.hi.z() - x.z());
      if (d < best) best = d, samples[i].position = x;
    }
  }
  const LatticeInputs in(std::move(samples), scene.cloud, tree);
  ASSERT_NE(in.index, nullptr);
  const std::vector<RigidTransform> steps = {RigidTransform::Translation({fo.bay_width, 0, 0})};
  const LatticeSearchOptions lo{.scan_alignment_iterations = 0};
  auto found = FindLatticeCandidate(*in.index, claimed, in.features, steps, in.validation, lo, 7);
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  const std::vector<SeededTransforms>& disjoint = found->disjoint;
  ASSERT_TRUE(found->best.has_value());
  ASSERT_EQ(disjoint.size(), 1u);
  // The row each result lies on: the majority of its points' elements.
  auto rows = [&](const ValidatedSymmetry& v) {
    std::size_t n[3] = {0, 0, 0};
    for (std::size_t p = 0; p < scene.cloud.size(); ++p)
      if (v.point_instance[p] >= 0) ++n[scene.label[p] >= 0 ? in_row[static_cast<std::size_t>(scene.label[p])] : 0];
    return std::array<std::size_t, 3>{n[0], n[1], n[2]};
  };
  const auto best_rows = rows(found->best->validated);
  const int best_row = best_rows[1] > best_rows[2] ? 1 : 2;
  for (std::size_t p = 0; p < claimed.size(); ++p)
    if (found->best->validated.point_instance[p] >= 0) claimed[p] = 1;
  auto other = ValidateLatticeJob(*in.index, claimed, in.features, disjoint[0], in.validation, lo);
  ASSERT_TRUE(other.ok()) << other.status().ToString();
  ASSERT_TRUE(other->has_value());
  const auto other_rows = rows((*other)->validated);
  const int row = 3 - best_row;
  std::size_t row_points = 0;
  for (std::size_t p = 0; p < scene.cloud.size(); ++p)
    row_points += scene.label[p] >= 0 && in_row[static_cast<std::size_t>(scene.label[p])] == row;
  std::printf("lattice search: best on row %d (%zu points), the disjoint runner-up on row %d: %zu of its %zu points, %zu elsewhere\n",
              best_row, best_rows[best_row], row, other_rows[row], row_points, other_rows[0] + other_rows[best_row]);
  EXPECT_GE(static_cast<double>(other_rows[row]), 0.6 * static_cast<double>(row_points));
  EXPECT_EQ(other_rows[best_row], 0u);
  EXPECT_EQ(ValidateLatticeJob(*in.index, claimed, in.features, SeededTransforms{}, in.validation, lo).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(LatticeSearchTest, BadOptionsAndNoStepsAreClear) {
  PointCloud cloud;
  cloud.positions = {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 0, 0)};
  const KdTree tree(cloud.positions);
  std::vector<LineSample> samples(1);
  FeatureGraph graph;
  std::vector<Base> bases;
  const LineFeatures features{samples, graph, bases, 0.01, 0.06, 1};
  auto index = BuildValidationIndex(cloud, tree, {}, 0.01, 1);
  ASSERT_TRUE(index.ok());
  LatticeSearchOptions bad;
  bad.seeds = 0;
  EXPECT_EQ(FindLatticeCandidate(**index, {}, features, {}, {}, bad, 1).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(FindLatticeCandidate(**index, {1}, features, {}, {}, {}, 1).status().code(), StatusCode::kInvalidArgument);
  auto none = FindLatticeCandidate(**index, {}, features, {}, {}, {}, 1);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->best.has_value());
}

}  // namespace
}  // namespace symscan
