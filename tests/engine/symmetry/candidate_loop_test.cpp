// ValidateLineCandidate (thesis 4.5.1) and PruneBlockingInstances: on a facade, a window symmetry whose
// transforms include the balcony windows is cut at every sill; dropping the instances that
// blocked the growth lets the plain windows' urshape grow to the whole window. The generator's
// true transforms stand in for the line matches.
#include "engine/symmetry/candidate_loop.h"

#include <cstdio>

#include <gtest/gtest.h>

#include "engine/pipeline/features_pipeline.h"
#include "tests/support/facade_scene.h"
#include "tests/support/glyph_plate.h"
#include "tests/support/scan_features.h"

namespace symscan {
namespace {

TEST(PruneBlockingInstancesTest, BlockingInstancesAreDroppedWhenTheRestGrowFurther) {
  const testing::FacadeScene scene = testing::GenerateFacadeScene({.points = 1'000'000, .stations = 3, .seed = 2});
  const KdTree tree(scene.cloud.positions);
  // Plain windows first (window 0 is the urshape), then the balcony windows: same opening,
  // different surroundings (a slab and parapet where the others have a sill).
  std::vector<int> plain, balcony;
  for (std::size_t e = 0; e < scene.elements.size(); ++e) {
    if (scene.elements[e].type == testing::FacadeElementType::kWindow) plain.push_back(static_cast<int>(e));
    if (scene.elements[e].type == testing::FacadeElementType::kBalconyWindow) balcony.push_back(static_cast<int>(e));
  }
  ASSERT_GE(plain.size(), 8u);
  ASSERT_GE(balcony.size(), 3u);
  const testing::FacadeElement& w0 = scene.elements[plain[0]];
  // Balcony windows share the opening geometry: their offset from window 0 is the difference
  // of the bounding boxes' top-left corners (lintel top, frame left edge).
  auto anchor = [&](int e) {
    const auto& el = scene.elements[e];
    return Eigen::Vector3d(0.5 * (el.lo.x() + el.hi.x()), 0, el.hi.z());
  };
  LineSymmetryCandidate lines;
  lines.base0 = 0;
  for (std::size_t i = 1; i < plain.size(); ++i) lines.matches.push_back({.transform = RigidTransform::Translation(anchor(plain[i]) - anchor(plain[0])), .score = 20, .segments = {}});
  for (int b : balcony) lines.matches.push_back({.transform = RigidTransform::Translation(anchor(b) - anchor(plain[0])), .score = 20, .segments = {}});
  // One base at the top-left corner inside window 0's frame: the growth seed.
  std::vector<LineSample> samples;
  FeatureGraph graph;
  std::vector<Base> bases(1);
  bases[0].corner = Eigen::Vector3f(static_cast<float>(0.5 * (w0.lo.x() + w0.hi.x()) - 0.64), -0.03f, static_cast<float>(w0.hi.z() - 0.04));
  const LineFeatures features{samples, graph, bases, 0.0138, 6 * 0.0138, 20};
  ValidationOptions vo;
  // Growth across flat gaps (ValidationOptions::max_flat_bridge) takes the plain windows' urshape
  // down the wall to where the balcony windows' slabs differ; with the default the urshape stops
  // at the sill, the balcony windows agree with it there and nothing blocks.
  vo.max_flat_bridge = vo.max_flat_steps;
  auto index = BuildValidationIndex(scene.cloud, tree, vo, features.epsilon_res, 18);
  ASSERT_TRUE(index.ok());
  auto all = ValidateLineCandidate(**index, {}, features, lines, vo, {}, NullProgress());
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  auto pruned = all;
  ASSERT_TRUE(PruneBlockingInstances(**index, {}, features, vo, {}, *pruned).ok());
  std::printf("all %zu instances: urshape %zu voxels; pruned to %zu instances: %zu voxels\n", all->validated.instances.size(),
              all->validated.urshape_voxels, pruned->validated.instances.size(), pruned->validated.urshape_voxels);
  EXPECT_GE(all->validated.instances.size(), plain.size() + balcony.size() - 2);
  // Every balcony window went; plain windows may go too where they differ from the rest (the
  // top floor's lintels meet the cornice), but most stay.
  std::size_t kept_plain = 0;
  for (std::size_t i = 1; i < pruned->validated.instances.size(); ++i) {
    const Eigen::Vector3d t = pruned->validated.instances[i].translation();
    bool is_plain = false;
    for (std::size_t j = 1; j < plain.size(); ++j) is_plain = is_plain || (t - (anchor(plain[j]) - anchor(plain[0]))).norm() < 1e-6;
    EXPECT_TRUE(is_plain) << "instance " << i << " at " << t.transpose();
    kept_plain += is_plain ? 1 : 0;
  }
  EXPECT_GE(kept_plain + 1, plain.size() / 2);
  EXPECT_GT(pruned->validated.urshape_voxels, 1.25 * all->validated.urshape_voxels);
  // The balcony windows' points stay free for a later round.
  for (std::size_t p = 0; p < scene.cloud.size(); ++p) {
    const int e = scene.label[p];
    if (e >= 0 && scene.elements[e].type == testing::FacadeElementType::kBalconyWindow) {
      ASSERT_EQ(pruned->validated.point_instance[p], -1) << p;
    }
  }
}

// The round's winner: a one-voxel urshape on 2,000 window corners (score 1 x 2001^2) against a
// window on 40 windows (300 voxels x 41^2, 200 points each). By the thesis' score alone the
// corners win; they cover 700 points, below a min_points of 1,000, so the windows do.
TEST(CandidateRankTest, CandidatesCoveringMinPointsWinOverHigherScores) {
  ValidatedSymmetry corners, windows;
  corners.urshape_voxels = 1;
  corners.instance_points.assign(2001, 0);
  for (std::size_t i = 0; i < 700; ++i) corners.instance_points[i] = 1;
  corners.score = 1.0 * 2001 * 2001;
  windows.urshape_voxels = 300;
  windows.instance_points.assign(41, 200);
  windows.score = 300.0 * 41 * 41;
  ASSERT_EQ(CoveredPoints(corners), 700u);
  ASSERT_EQ(CoveredPoints(windows), 8200u);
  EXPECT_TRUE(RanksAbove(corners, windows, 0));  // min_points off: the thesis' order
  EXPECT_FALSE(RanksAbove(windows, corners, 0));
  EXPECT_TRUE(RanksAbove(windows, corners, 1000));
  EXPECT_FALSE(RanksAbove(corners, windows, 1000));
  // Neither covers min_points: the score decides again; ties keep the earlier candidate.
  EXPECT_TRUE(RanksAbove(corners, windows, 100000));
  EXPECT_FALSE(RanksAbove(windows, windows, 1000));
}

// The 5 inner loops of a round often return one candidate several times (pre-emption keeps the
// best B0s of the same usable set): each distinct candidate is validated once, and the copies
// carry the same result as validating them one by one.
TEST(CandidateLoopTest, RepeatedCandidatesAreValidatedOnce) {
  const auto plate = testing::GenerateGlyphPlate({.seed = 5});
  ValidationOptions vo;
  auto scan = testing::ComputeScanFeatures(plate.cloud, {.seed = 3}, vo);
  ASSERT_TRUE(scan.ok()) << scan.status().ToString();
  const LineFeatures& features = *(*scan)->features;
  const auto& index = (*scan)->index;
  InnerLoopOptions io;
  io.min_match_score = 8;
  auto loop = RunCandidateLoop(*index, {}, features, {}, io, vo, {}, 7);
  ASSERT_TRUE(loop.ok()) << loop.status().ToString();
  ASSERT_TRUE(loop->best.has_value());
  std::printf("%zu candidates, %zu validations\n", loop->all.size(), loop->validations);
  EXPECT_LT(loop->validations, loop->all.size());
  for (const SymmetryCandidate& c : loop->all) {
    auto alone = ValidateLineCandidate(*index, {}, features, c.lines, vo, {}, NullProgress());
    ASSERT_TRUE(alone.ok()) << alone.status().ToString();
    EXPECT_EQ(alone->validated.point_instance, c.validated.point_instance);
    ASSERT_EQ(alone->validated.instances.size(), c.validated.instances.size());
    for (std::size_t i = 0; i < c.validated.instances.size(); ++i)
      EXPECT_EQ(alone->validated.instances[i].RowMajor(), c.validated.instances[i].RowMajor());
  }
}

// A candidate as validated on a 20-point scan: the given points, alternately instances 0 and 1.
SymmetryCandidate Claiming(std::vector<std::uint32_t> points, double score) {
  SymmetryCandidate c;
  std::vector<std::pair<std::uint32_t, std::int32_t>> entries;
  for (std::uint32_t p : points) entries.emplace_back(p, static_cast<std::int32_t>(p % 2));
  c.validated.point_instance = PointLabels(20, entries);
  c.validated.instance_points = {points.size() / 2, points.size() - points.size() / 2};
  c.validated.score = score;
  return c;
}

// The winner claims points 0-3. The runner-ups, best first: one overlapping it (left out), one
// disjoint (kept), one overlapping that kept one (left out), one disjoint but covering too few
// points (left out), one disjoint (kept).
TEST(DisjointCandidatesTest, OverlapsAndSmallCandidatesAreLeftOut) {
  std::vector<SymmetryCandidate> all;
  all.push_back(Claiming({8, 9, 10}, 50));          // 0: disjoint, kept second
  all.push_back(Claiming({0, 1, 2, 3}, 100));       // 1: the winner
  all.push_back(Claiming({3, 4, 5}, 90));           // 2: overlaps the winner
  all.push_back(Claiming({6, 7, 11}, 80));          // 3: disjoint, kept first
  all.push_back(Claiming({11, 12, 13}, 70));        // 4: overlaps 3
  all.push_back(Claiming({15}, 60));                // 5: one point only
  EXPECT_EQ(DisjointCandidates(all, 1, 2), (std::vector<std::size_t>{3, 0}));
  // Without a min_points floor the one-point candidate is disjoint too.
  EXPECT_EQ(DisjointCandidates(all, 1, 0), (std::vector<std::size_t>{3, 5, 0}));
  EXPECT_TRUE(DisjointCandidates(all, 6, 2).empty());  // no such winner
}

TEST(CandidateLoopOptionsTest, BadOptionsAreRefused) {
  CandidateLoopOptions o;
  o.max_block_fraction = 1.5;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
  o = {};
  o.min_growth_gain = 0.5;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
  o = {};
  o.disjoint_min_score_fraction = 1.5;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
  o.disjoint_min_score_fraction = -0.1;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
