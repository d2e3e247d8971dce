#include "engine/pipeline/features_pipeline.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "tests/support/facade_scene.h"
#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

ScanData BoxScan(double noise, std::uint64_t seed = 1) {
  ScanData in;
  in.cloud = testing::SampleBox({0.6, 0.5, 0.4}, {.spacing = 0.01, .noise = noise, .seed = seed});
  in.cloud.normals.clear();  // the pipeline estimates them
  return in;
}

TEST(FeaturesPipelineTest, BoxWithEstimatedNormalsGivesTwelveLinesAndBases) {
  auto r = RunFeatures(BoxScan(0), {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->normals_estimated);
  EXPECT_TRUE(r->epsilon_res.estimated);
  EXPECT_NEAR(r->epsilon_res.value, 0.009, 0.002);
  std::size_t big = 0;
  for (const auto& c : r->graph.clusters) big += c.members.size() >= 4 ? 1 : 0;
  EXPECT_EQ(big, 12u);
  EXPECT_GE(r->bases.size(), 48u);  // 24 corner pairs, both orderings, at least
  EXPECT_EQ(r->bases.size() % 2, 0u);
  EXPECT_TRUE(r->warnings.empty());
}

TEST(FeaturesPipelineTest, NoisyBoxStillGivesTwelveLines) {
  auto r = RunFeatures(BoxScan(0.5 * 0.009, 7), {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  std::size_t big = 0;
  for (const auto& c : r->graph.clusters) big += c.members.size() >= 4 ? 1 : 0;
  EXPECT_EQ(big, 12u);
}

TEST(FeaturesPipelineTest, NoisyCylinderWithEstimatedNormalsGivesRimArcs) {
  const double radius = 0.25, height = 0.4;
  ScanData in;
  in.cloud = testing::SampleCylinder(radius, height, true, {.spacing = 0.01, .noise = 0.0045, .seed = 4});
  in.cloud.normals.clear();
  auto r = RunFeatures(std::move(in), {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_GT(r->lines.size(), 30u);
  std::size_t good = 0;
  for (const LineSample& s : r->lines) {
    const double rad = std::hypot(s.position.x(), s.position.y());
    const double dz = std::min<double>(std::fabs(s.position.z()), std::fabs(s.position.z() - height));
    if (std::hypot(rad - radius, dz) < 0.02 && std::fabs(s.line_curvature - 1.0 / radius) < 0.15 / radius) ++good;
  }
  // Per sample the noise shows; per cluster (a run along one rim) the mean is accurate.
  EXPECT_GT(static_cast<double>(good) / r->lines.size(), 0.75);
  std::size_t rim_clusters = 0, rim_samples = 0;
  for (const auto& c : r->graph.clusters) {
    if (c.members.size() < 8) continue;
    EXPECT_NEAR(c.line_curvature, 1.0 / radius, 0.1 / radius);
    ++rim_clusters;
    rim_samples += c.members.size();
  }
  EXPECT_GE(rim_clusters, 2u);
  EXPECT_GT(static_cast<double>(rim_samples) / r->lines.size(), 0.6);
}

TEST(FeaturesPipelineTest, PlaneGivesNoLines) {
  ScanData in;
  in.cloud = testing::SamplePlane(1, 1, {.spacing = 0.01, .noise = 0.004, .seed = 3});
  in.cloud.normals.clear();
  auto r = RunFeatures(std::move(in), {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->lines.size(), 0u);
  EXPECT_EQ(r->bases.size(), 0u);
  ASSERT_EQ(r->warnings.size(), 1u);  // the user is told why detection will find nothing
  EXPECT_NE(r->warnings[0].find("only 0 bases"), std::string::npos) << r->warnings[0];
  EXPECT_NE(r->warnings[0].find("no sharp features"), std::string::npos) << r->warnings[0];
}

TEST(FeaturesPipelineTest, FewBasesOnANoisyScanAreBlamedOnTheNoise) {
  FeaturesResult r;
  r.epsilon_res.value = 0.014;
  r.sampling.noise = 0.0057;
  r.lines.resize(599);
  r.graph.clusters.resize(493);
  r.bases.resize(2);
  auto w = FeatureWarnings(r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("only 2 bases"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("599 line samples in 493 clusters"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("noise is estimated at 0.41 eps_res"), std::string::npos) << w[0];
  r.sampling.noise = 0.002;  // a clean scan with few features: no blame on the noise
  w = FeatureWarnings(r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].find("noise"), std::string::npos) << w[0];
  r.bases.resize(kFewBases);
  EXPECT_TRUE(FeatureWarnings(r).empty());
}

// The facade both noisy-scan tests read, built once, and the features stage on it.
StatusOr<FeaturesResult> FeaturesOfNoisyFacade(const FeaturesOptions& o) {
  static const testing::FacadeScene scene = testing::GenerateFacadeScene(
      {.points = 400'000, .floors = 3, .windows_per_floor = 3, .trees = 0, .stations = 3, .noise = 0.006, .seed = 3});
  ScanData in;
  in.cloud = scene.cloud;
  auto r = RunFeatures(std::move(in), o);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r;
}

// The thesis' line settings alone: no noisy-scan settings, no finer-scale fallbacks.
FeaturesOptions ThesisLineSettings() {
  FeaturesOptions o;
  o.noisy.above_noise_res = 1e9;
  o.fine_fallback_ratio = o.thin_fallback_factor = 0;
  return o;
}

// A facade at range noise 0.5 eps_res (6 mm; its estimate, the normal component, is about
// 0.4 eps_res): with the thesis' settings its lines break into short pieces that form almost no
// bases; the noisy-scan settings (FeaturesOptions::noisy) keep them together. A noise-free box
// stays on the defaults.
TEST(FeaturesPipelineTest, NoisyScansGetTheNoisyLineSettings) {
  auto adapted = FeaturesOfNoisyFacade({});
  auto thesis = FeaturesOfNoisyFacade(ThesisLineSettings());
  ASSERT_TRUE(adapted.ok() && thesis.ok());
  std::printf("noise %.2f eps_res: noisy settings %zu samples, %zu clusters, %zu bases; defaults %zu, %zu, %zu\n",
              adapted->sampling.noise / adapted->epsilon_res.value, adapted->lines.size(), adapted->graph.clusters.size(),
              adapted->bases.size(), thesis->lines.size(), thesis->graph.clusters.size(), thesis->bases.size());
  EXPECT_TRUE(adapted->noise_adapted);
  EXPECT_FALSE(thesis->noise_adapted);
  EXPECT_GT(adapted->sampling.noise, 0.3 * adapted->epsilon_res.value);
  EXPECT_GT(adapted->lines.size(), 2 * thesis->lines.size());
  EXPECT_GE(adapted->bases.size(), 4 * std::max<std::size_t>(thesis->bases.size(), 5));
  auto box = RunFeatures(BoxScan(0), {});
  ASSERT_TRUE(box.ok());
  EXPECT_FALSE(box->noise_adapted);
  FeaturesOptions bad;
  bad.noisy.normal_flip_cos = 0.5;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
  bad = {};
  bad.noisy.above_noise_res = 0;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
}

// A noisy facade under the thesis' line settings alone breaks its lines into pieces that form
// fewer than 2 bases; the fallback to a finer feature scale (thin_fallback_factor) finds bases.
TEST(FeaturesPipelineTest, TooFewBasesFallBackToAFinerFeatureScale) {
  auto without = FeaturesOfNoisyFacade(ThesisLineSettings());
  FeaturesOptions fallback;
  fallback.noisy.above_noise_res = 1e9;
  auto with = FeaturesOfNoisyFacade(fallback);
  ASSERT_TRUE(without.ok() && with.ok());
  EXPECT_LT(without->bases.size(), 2u);
  EXPECT_GE(with->bases.size(), 10u);
  EXPECT_LT(with->epsilon_feat, 0.75 * without->epsilon_feat);
  EXPECT_NE(with->epsilon_res.derivation.find("bases, so eps_res ="), std::string::npos) << with->epsilon_res.derivation;
  FeaturesOptions bad;
  bad.thin_fallback_factor = 1;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
  bad = {};
  bad.fine_fallback_ratio = -0.1;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
}

// A board 3 cm proud of a plate, scanned from straight above: its sides are not sampled.
ScanData BoardOnPlateScan() {
  ScanData in;
  constexpr double h = 0.01;
  auto add = [&](double x, double y, double z) { in.cloud.positions.emplace_back(x, y, z); };
  for (int i = 0; i <= 80; ++i)
    for (int j = 0; j <= 60; ++j) {
      const double x = i * h, y = j * h;
      const bool under = x > 0.25 && x < 0.55 && y > 0.2 && y < 0.4;
      add(x, y, under ? 0.03 : 0.0);
    }
  return in;
}

TEST(FeaturesPipelineTest, BorderLinesAreAddedOnlyWhenAskedFor) {
  auto off = RunFeatures(BoardOnPlateScan(), {});
  ASSERT_TRUE(off.ok()) << off.status().ToString();
  EXPECT_EQ(off->border_stats.kept, 0u);
  FeaturesOptions o;
  o.border_lines = true;
  auto on = RunFeatures(BoardOnPlateScan(), o);
  ASSERT_TRUE(on.ok()) << on.status().ToString();
  EXPECT_GT(on->border_stats.border_points, 0u);
  EXPECT_EQ(on->lines.size(), off->lines.size() + on->border_stats.kept);
  EXPECT_TRUE(std::any_of(on->timings.begin(), on->timings.end(), [](const StageTiming& t) { return t.stage == "border_lines"; }));
  // The plate's own edges are the scan's extent: no border sample lies there.
  for (std::size_t i = off->lines.size(); i < on->lines.size(); ++i) {
    const Eigen::Vector3f& p = on->lines[i].position;
    EXPECT_GT(p.x(), 0.2f);
    EXPECT_LT(p.x(), 0.6f);
  }
}

TEST(FeaturesPipelineTest, MeshInputUsesExactLines) {
  ScanData in;
  in.mesh = testing::BoxMesh({1, 1, 1});
  auto r = RunFeatures(std::move(in), {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->from_mesh);
  EXPECT_EQ(r->mesh_line_stats.runs, 12u);
  EXPECT_EQ(r->graph.clusters.size(), 12u);
  EXPECT_GT(r->bases.size(), 0u);
}

TEST(FeaturesPipelineTest, EveryMeshSampleCarriesItsPieceThroughTheSpatialSort) {
  // Two boxes apart, the second 3 units along x: each sample's piece is its box.
  ScanData in;
  in.mesh = testing::BoxMesh({1, 1, 1});
  const TriangleMesh second = testing::BoxMesh({1, 1, 1});
  const auto base = static_cast<std::uint32_t>(in.mesh->vertices.size());
  for (const auto& v : second.vertices) in.mesh->vertices.push_back(v + Eigen::Vector3f(3, 0, 0));
  for (const auto& f : second.faces) in.mesh->faces.push_back({base + f[0], base + f[1], base + f[2]});
  auto r = RunFeatures(std::move(in), {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->point_part.size(), r->cloud.size());
  std::size_t first = 0;
  for (std::size_t i = 0; i < r->cloud.size(); ++i) {
    const double x = r->cloud.positions[i].x() + r->cloud.origin.x();
    EXPECT_EQ(r->point_part[i], x < 2 ? 0 : 1) << i;
    first += x < 2;
  }
  EXPECT_GT(first, r->cloud.size() / 3);
  EXPECT_LT(first, 2 * r->cloud.size() / 3);
  EXPECT_TRUE(RunFeatures(BoxScan(0), {})->point_part.empty());  // scans have no pieces
}

TEST(FeaturesPipelineTest, BadParametersAndTinyInputsAreRefused) {
  FeaturesOptions bad;
  bad.epsilon_res = -1.0;
  EXPECT_EQ(RunFeatures(BoxScan(0), bad).status().code(), StatusCode::kInvalidArgument);
  FeaturesOptions bad_threads;
  bad_threads.threads = -3;
  EXPECT_EQ(bad_threads.Validate().code(), StatusCode::kInvalidArgument);
  ScanData few;
  few.cloud.positions.assign(10, Eigen::Vector3f::Zero());
  EXPECT_EQ(RunFeatures(std::move(few), {}).status().code(), StatusCode::kFailedPrecondition);
}

TEST(FeaturesPipelineTest, SameSeedSameOutputForEveryThreadCount) {
  auto a = RunFeatures(BoxScan(0.003, 5), {.threads = 1, .seed = 9});
  auto b = RunFeatures(BoxScan(0.003, 5), {.threads = 2, .seed = 9});
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->lines.size(), b->lines.size());
  for (std::size_t i = 0; i < a->lines.size(); ++i) {
    EXPECT_EQ(a->lines[i].position, b->lines[i].position);
    EXPECT_EQ(a->lines[i].tangent, b->lines[i].tangent);
  }
  EXPECT_EQ(a->bases.size(), b->bases.size());
}

}  // namespace
}  // namespace symscan
