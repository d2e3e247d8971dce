// ICL accuracy (thesis 4.3.2, Fig. 4.6): two independent scans of the same scene, lines
// extracted separately, aligned with a maximum error below 0.6 % of the longest bbox side.
#include "engine/matching/iterative_closest_lines.h"

#include <gtest/gtest.h>

#include "engine/pipeline/features_pipeline.h"
#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

// Three boxes and a capped cylinder, sampled with `seed` (independent samplings = disjoint scans).
PointCloud Scene(std::uint64_t seed, double noise) {
  PointCloud all;
  auto add = [&](PointCloud part, const Eigen::Vector3f& offset) {
    for (auto& p : part.positions) all.positions.push_back(p + offset);
  };
  const testing::SampleOptions o{.spacing = 0.01, .noise = noise, .jitter = 0.45, .seed = seed};
  add(testing::SampleBox({0.6, 0.4, 0.3}, o), {0, 0, 0});
  add(testing::SampleBox({0.2, 0.2, 0.5}, {.spacing = 0.01, .noise = noise, .jitter = 0.45, .seed = seed + 10}), {0.8f, 0.1f, 0});
  add(testing::SampleBox({0.3, 0.5, 0.15}, {.spacing = 0.01, .noise = noise, .jitter = 0.45, .seed = seed + 20}), {0.2f, 0.6f, 0});
  add(testing::SampleCylinder(0.15, 0.25, true, {.spacing = 0.01, .noise = noise, .jitter = 0.45, .seed = seed + 30}), {1.2f, 0.8f, 0});
  return all;
}

std::vector<LineSample> Lines(PointCloud c) {
  ScanData in;
  in.cloud = std::move(c);
  auto r = RunFeatures(std::move(in), {.epsilon_res = 0.01});
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? r->lines : std::vector<LineSample>{};
}

std::vector<LineSample> Transformed(std::vector<LineSample> lines, const RigidTransform& t) {
  for (auto& s : lines) {
    s.position = t.Apply(s.position.cast<double>()).cast<float>();
    s.tangent = t.ApplyToVector(s.tangent.cast<double>()).cast<float>();
    s.normal = t.ApplyToVector(s.normal.cast<double>()).cast<float>();
  }
  return lines;
}

// Max displacement between two transforms over the corners of a box, over its longest side.
double RelativeMaxError(const RigidTransform& a, const RigidTransform& b, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  double err = 0;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(), (c & 4) ? hi.z() : lo.z());
    err = std::max(err, (a.Apply(p) - b.Apply(p)).norm());
  }
  return err / (hi - lo).maxCoeff();
}

TEST(IterativeClosestLinesTest, AlignsTwoIndependentScansWithinThesisAccuracy) {
  const auto a = Lines(Scene(1, 0.003));
  const auto b = Lines(Scene(2, 0.003));
  ASSERT_GT(a.size(), 100u);
  ASSERT_GT(b.size(), 100u);
  const Eigen::Vector3d lo(0, 0, 0), hi(1.35, 1.1, 0.5);
  const RigidTransform truth = *RigidTransform::FromLinearTranslation(
      Eigen::AngleAxisd(0.07, Eigen::Vector3d(0.3, -0.5, 1).normalized()).toRotationMatrix(), Eigen::Vector3d(0.03, -0.02, 0.015));
  // b moved by `truth`; ICL must find truth^-1 from the identity.
  const auto moved = Transformed(b, truth);
  IclSolver solver(a);
  auto r = solver.Align(moved, RigidTransform(), {.sigma = 0.01, .max_distance_sigmas = 8});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const double err = RelativeMaxError(r->transform * truth, RigidTransform(), lo, hi);
  std::printf("ICL max alignment error: %.4f %% of the longest bbox side (thesis: 0.6 %%)\n", 100 * err);
  EXPECT_LT(err, 0.006) << "max error " << 100 * err << " % of the longest side";
  EXPECT_GT(r->correspondences, b.size() / 2);
  EXPECT_FALSE(r->transform.is_reflection());
  // Candidates bounded to max_distance + eps_feat (0.05 here; the inner loop's rule): same accuracy.
  auto bounded = solver.Align(moved, RigidTransform(), {.sigma = 0.01, .max_distance_sigmas = 8, .candidate_radius = 0.08 + 0.05});
  ASSERT_TRUE(bounded.ok()) << bounded.status().ToString();
  EXPECT_LT(RelativeMaxError(bounded->transform * truth, RigidTransform(), lo, hi), 0.006);
  EXPECT_EQ(solver.Align(moved, RigidTransform(), {.sigma = 0.01, .candidate_radius = -1}).status().code(), StatusCode::kInvalidArgument);
}

TEST(IterativeClosestLinesTest, RefinesAReflectionAndKeepsIt) {
  const auto a = Lines(Scene(3, 0));
  ASSERT_GT(a.size(), 100u);
  // Mirror the scene through x = 0.7 and align the mirror image back onto itself.
  const RigidTransform mirror = RigidTransform::PlaneReflection({1, 0, 0}, 0.7);
  const auto mirrored = Transformed(a, mirror);
  const RigidTransform nudge = *RigidTransform::FromLinearTranslation(
      Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d(0.01, 0.005, 0));
  IclSolver solver(mirrored);
  auto r = solver.Align(a, nudge * mirror, {.sigma = 0.01, .max_distance_sigmas = 6});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->transform.is_reflection());
  EXPECT_LT(RelativeMaxError(r->transform, mirror, {0, 0, 0}, {1.35, 1.1, 0.5}), 0.003);
}

TEST(IterativeClosestLinesTest, FailsCleanlyWithoutCorrespondences) {
  std::vector<LineSample> a(10), b(10);
  for (int i = 0; i < 10; ++i) a[i].position = {static_cast<float>(i), 0, 0}, b[i].position = {static_cast<float>(i), 50, 0};
  IclSolver solver(a);
  EXPECT_EQ(solver.Align(b, RigidTransform(), {.sigma = 0.01}).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(solver.Align(b, RigidTransform(), {.sigma = 0}).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
