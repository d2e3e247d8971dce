#include "tests/eval/detection_metrics.h"

#include <cmath>

#include <gtest/gtest.h>

namespace symscan::eval {
namespace {

// A floor with three copies of an L-shaped part (one mirrored) and two copies of a post.
struct Fixture {
  LabelledMesh mesh;
  SimulatedScan scan;
  Fixture() {
    mesh.AddQuad({-4, -4, 0}, {4, -4, 0}, {4, 4, 0}, {-4, 4, 0}, RigidTransform(), -1);
    const int l = mesh.AddType("L"), post = mesh.AddType("post");
    const RigidTransform yaw = RigidTransform::Orthonormalized(
        Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d(1.5, 1.0, 0));
    const RigidTransform placements[3] = {RigidTransform::Translation({-2, -1, 0}), yaw,
                                          RigidTransform::Translation({0.5, -2, 0}) *
                                              RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), 0)};
    for (const RigidTransform& t : placements) {
      const int e = mesh.AddElement(l, t);
      mesh.AddBox({0, 0, 0}, {0.8, 0.2, 0.3}, t, e);
      mesh.AddBox({0, 0.2, 0}, {0.2, 0.6, 0.3}, t, e);
    }
    for (const double x : {-1.0, 2.5}) {
      const RigidTransform t = RigidTransform::Translation({x, 2.5, 0});
      mesh.AddBox({0, 0, 0}, {0.15, 0.15, 0.9}, t, mesh.AddElement(post, t));
    }
    scan = SimulateScan(mesh, {.stations = {{0, -6, 3}, {5, 5, 3}, {-5, 4, 3}}, .angular_step = 0.004, .dropout = 0});
  }
  // Ground-truth labels: one symmetry per type, its instances the elements in order.
  DetectionLabels Truth() const {
    DetectionLabels d;
    d.point_symmetry.assign(scan.cloud.size(), -1);
    d.point_instance.assign(scan.cloud.size(), -1);
    d.transforms.resize(2);
    std::vector<int> instance_of(mesh.elements.size());
    for (std::size_t e = 0; e < mesh.elements.size(); ++e) {
      auto& ts = d.transforms[static_cast<std::size_t>(mesh.elements[e].type)];
      instance_of[e] = static_cast<int>(ts.size());
      ts.push_back(mesh.elements[e].placement);
    }
    for (std::size_t p = 0; p < scan.cloud.size(); ++p) {
      const int e = scan.element[p];
      if (e < 0) continue;
      d.point_symmetry[p] = mesh.elements[static_cast<std::size_t>(e)].type;
      d.point_instance[p] = instance_of[static_cast<std::size_t>(e)];
    }
    return d;
  }
  ScoreOptions Options() const { return {.tolerance = 0.02}; }
};

TEST(DetectionMetricsTest, TheTrueDecompositionScoresOne) {
  const Fixture f;
  const auto s = ScoreDetection(f.mesh, f.scan, f.Truth(), f.Options());
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->eligible_elements, 5u);
  EXPECT_DOUBLE_EQ(s->recall_strict, 1.0);
  EXPECT_DOUBLE_EQ(s->recall_loose, 1.0);
  EXPECT_EQ(s->pairs, 3u * 2 + 2);
  EXPECT_DOUBLE_EQ(s->precision, 1.0);
  EXPECT_EQ(s->mixed_type_symmetries, 0u);
  EXPECT_DOUBLE_EQ(s->background_labelled, 0.0);
}

TEST(DetectionMetricsTest, AWrongTransformIsSeenThoughTheLabelsArePure) {
  const Fixture f;
  DetectionLabels d = f.Truth();
  d.transforms[0][2] = RigidTransform::Translation({0.3, 0, 0}) * d.transforms[0][2];
  const auto s = ScoreDetection(f.mesh, f.scan, d, f.Options());
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->wrong_pairs, 4u);  // (0,2), (1,2), (2,0), (2,1)
  EXPECT_LT(s->precision, 0.8);
  EXPECT_DOUBLE_EQ(s->recall_strict, 1.0);  // labels alone still look perfect
  // The unreflected transform for the mirrored copy is wrong too.
  DetectionLabels r = f.Truth();
  r.transforms[0][2] = RigidTransform::Translation({0.5, -2, 0});
  EXPECT_GE(ScoreDetection(f.mesh, f.scan, r, f.Options())->wrong_pairs, 4u);
}

// An instance may be a small piece of a large element (a quarter of a surface of revolution):
// mapped exactly onto the same piece of another copy, its pair is right; mapped onto a copy its
// partner does not label, it is wrong.
TEST(DetectionMetricsTest, APieceOfALargeElementMappedOntoItsCopyIsRight) {
  const Fixture f;
  DetectionLabels d;
  d.point_symmetry.assign(f.scan.cloud.size(), -1);
  d.point_instance.assign(f.scan.cloud.size(), -1);
  d.transforms = {{f.mesh.elements[0].placement, f.mesh.elements[1].placement}};
  std::size_t piece = 0, element = 0;
  for (std::size_t p = 0; p < f.scan.cloud.size(); ++p) {
    const int e = f.scan.element[p];
    if (e != 0 && e != 1) continue;
    element += e == 0;
    const Eigen::Vector3d local =
        f.mesh.elements[static_cast<std::size_t>(e)].placement.Inverse().Apply(f.scan.true_position[p].cast<double>());
    if (local.x() > 0.06 || local.y() > 0.2) continue;  // the L's end: a few % of it
    d.point_symmetry[p] = 0;
    d.point_instance[p] = e;
    piece += e == 0;
  }
  ASSERT_GT(piece, 5u);
  ASSERT_LT(static_cast<double>(piece), 0.1 * static_cast<double>(element));
  const auto s = ScoreDetection(f.mesh, f.scan, d, f.Options());
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->pairs, 2u);
  EXPECT_EQ(s->wrong_pairs, 0u);
  d.transforms[0][1] = f.mesh.elements[2].placement;  // the mirrored copy: no point of instance 1 there
  const auto w = ScoreDetection(f.mesh, f.scan, d, f.Options());
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w->wrong_pairs, 2u);
}

TEST(DetectionMetricsTest, PiecesDoNotCountAsFoundButTheLooseRecallSeesThem) {
  const Fixture f;
  DetectionLabels d = f.Truth();
  // Each L cut into three interleaved pieces (a checkerboard of 10 cm cells), three instances.
  std::vector<std::vector<RigidTransform>> ts = {{}, d.transforms[1]};
  for (std::size_t e = 0; e < 3; ++e) {
    for (int piece = 0; piece < 3; ++piece) ts[0].push_back(f.mesh.elements[e].placement);
  }
  d.transforms = ts;
  for (std::size_t p = 0; p < f.scan.cloud.size(); ++p) {
    const int e = f.scan.element[p];
    if (e < 0 || e > 2) continue;
    const Eigen::Vector3d local =
        f.mesh.elements[static_cast<std::size_t>(e)].placement.Inverse().Apply(f.scan.true_position[p].cast<double>());
    const int cell = static_cast<int>(std::floor(local.x() / 0.1)) + static_cast<int>(std::floor(local.y() / 0.1)) +
                     static_cast<int>(std::floor(local.z() / 0.1));
    d.point_instance[p] = 3 * e + ((cell % 3) + 3) % 3;
  }
  const auto s = ScoreDetection(f.mesh, f.scan, d, f.Options());
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->found_strict, 2u);  // the posts only
  EXPECT_EQ(s->found_loose, 5u);
}

TEST(DetectionMetricsTest, MixedTypesAndBackgroundAreReported) {
  const Fixture f;
  DetectionLabels d = f.Truth();
  // Merge the post symmetry into the L one, and label every floor point as instance 0.
  for (std::size_t p = 0; p < f.scan.cloud.size(); ++p) {
    if (d.point_symmetry[p] == 1) {
      d.point_symmetry[p] = 0;
      d.point_instance[p] += 3;
    } else if (f.scan.element[p] < 0) {
      d.point_symmetry[p] = 0;
      d.point_instance[p] = 0;
    }
  }
  for (const auto& t : d.transforms[1]) d.transforms[0].push_back(t);
  d.transforms.resize(1);
  const auto s = ScoreDetection(f.mesh, f.scan, d, f.Options());
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->mixed_type_symmetries, 1u);
  EXPECT_DOUBLE_EQ(s->background_labelled, 1.0);
  EXPECT_GT(s->labelled_background, 0.5);
  // Posts mapped onto Ls and Ls onto posts: (3|4 -> 0..2) and (1|2 -> 3|4).
  EXPECT_GE(s->wrong_pairs, 10u);
  EXPECT_LT(s->precision, 1.0);
}

TEST(DetectionMetricsTest, MalformedLabelsAreRefused) {
  const Fixture f;
  DetectionLabels d = f.Truth();
  d.point_symmetry.pop_back();
  EXPECT_FALSE(ScoreDetection(f.mesh, f.scan, d, f.Options()).ok());
  d = f.Truth();
  d.transforms[1].pop_back();
  const auto s = ScoreDetection(f.mesh, f.scan, d, f.Options());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("no transform"), std::string::npos);
  EXPECT_FALSE(ScoreDetection(f.mesh, f.scan, f.Truth(), {.tolerance = 0}).ok());
}

}  // namespace
}  // namespace symscan::eval
