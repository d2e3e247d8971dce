// RanSaC inner loop on the glyph plate (thesis Fig. 4.8 setup): the best candidate's matches
// are the true relative transforms between copies of one glyph, mirrors included.
#include "engine/symmetry/ransac_inner_loop.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <map>
#include <tuple>

#include "engine/core/threading.h"
#include "engine/pipeline/features_pipeline.h"
#include "tests/eval/labelled_mesh.h"
#include "tests/support/glyph_plate.h"

namespace symscan {
namespace {

class InnerLoopTest : public ::testing::Test {
 protected:
  void SetUp() override { Build(0.0, 5); }
  void Build(double noise, std::uint64_t seed) {
    plate_ = testing::GenerateGlyphPlate({.copies_per_type = 4, .mirrored_per_type = 1, .noise = noise, .seed = seed});
    ScanData in;
    in.cloud = plate_.cloud;
    auto r = RunFeatures(std::move(in), {.seed = 3});
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    features_ = std::move(r).value();
    // The features cloud is Z-ordered; map labels through input_index.
    labels_.resize(features_.cloud.size());
    for (std::size_t i = 0; i < labels_.size(); ++i) labels_[i] = plate_.label[features_.input_index[i]];
    tree_ = std::make_unique<KdTree>(features_.cloud.positions);
  }

  std::vector<std::uint32_t> AllBases() const {
    std::vector<std::uint32_t> all(features_.bases.size());
    for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
    return all;
  }

  LineFeatures View() const {
    const Bounds b = ComputeBounds(features_.cloud.positions);
    return {features_.lines, features_.graph, features_.bases, features_.epsilon_res.value, features_.epsilon_feat, b.diagonal()};
  }

  // Glyph instance at a position: the most common glyph label among the nearest points (base
  // corners on a glyph's foot sit between glyph and plate points), -1 if none is near.
  int InstanceAt(const Eigen::Vector3f& p) const {
    std::vector<Neighbor> nb;
    tree_->Knn(p, 24, nb);
    std::map<int, int> votes;
    for (const auto& [j, d2] : nb)
      if (labels_[j] >= 0 && d2 < 0.05f * 0.05f) ++votes[labels_[j]];
    int best = -1, count = 0;
    for (const auto& [l, c] : votes)
      if (c > count) best = l, count = c;
    return best;
  }

  testing::GlyphPlate plate_;
  FeaturesResult features_;
  std::vector<int> labels_;
  std::unique_ptr<KdTree> tree_;
};

class InnerLoopMatchTest : public InnerLoopTest, public ::testing::WithParamInterface<std::tuple<double, int>> {};

TEST_P(InnerLoopMatchTest, BestCandidateMapsOneGlyphOntoItsCopies) {
  const auto [noise, seed] = GetParam();
  Build(noise, static_cast<std::uint64_t>(seed));
  InnerLoopOptions o;
  o.trials = 60;
  o.min_match_score = 8;  // a glyph carries ~40 line samples at this resolution
  o.seed = 11;
  auto cand = RunInnerLoop(View(), o);
  ASSERT_TRUE(cand.ok()) << cand.status().ToString();
  ASSERT_GE(cand->matches.size(), 2u) << "score " << cand->score;
  const Base& b0 = features_.bases[cand->base0];
  const int src = InstanceAt(b0.corner);
  ASSERT_GE(src, 0) << "B0 lies on the plate";
  // The inner loop is local (growth stops at 10 % of the model size), so a candidate also
  // holds partial matches such as a stroke corner onto its own mirror image; geometric
  // validation decides between them. The claim to check: for the other copies of B0's glyph,
  // the true relative transform (with the right reflection flag) is among the matches.
  std::map<int, bool> found_on, best_is_true;
  std::map<int, double> best_score;
  for (const LineMatch& m : cand->matches) {
    const int dst = InstanceAt(features_.bases[m.base].corner);
    if (dst < 0 || dst == src || plate_.instances[dst].type != plate_.instances[src].type) continue;
    const RigidTransform truth = plate_.instances[dst].transform * plate_.instances[src].transform.Inverse();
    const Eigen::Vector3d c = plate_.instances[src].transform.Apply(Eigen::Vector3d(0, 0, 0.05));
    const bool is_true = m.transform.is_reflection() == truth.is_reflection() &&
                         truth.RotationAngleTo(m.transform) < 1.0 * M_PI / 180.0 &&
                         (truth.Apply(c) - m.transform.Apply(c)).norm() < 0.01;
    found_on[dst] = found_on[dst] || is_true;
    if (!best_score.count(dst) || m.score > best_score[dst]) best_score[dst] = m.score, best_is_true[dst] = is_true;
  }
  int same_type_copies = 0, found = 0, best = 0, mirrored = 0;
  for (std::size_t k = 0; k < plate_.instances.size(); ++k) {
    if (static_cast<int>(k) == src || plate_.instances[k].type != plate_.instances[src].type) continue;
    ++same_type_copies;
    if (found_on[static_cast<int>(k)]) {
      ++found;
      mirrored += plate_.instances[k].transform.is_reflection() != plate_.instances[src].transform.is_reflection();
    }
    best += best_is_true[static_cast<int>(k)] ? 1 : 0;
  }
  EXPECT_GE(found, same_type_copies - 1) << "of " << same_type_copies << " other copies";
  std::printf("inner loop: B0 on copy %d (%s): true transform found for %d of %d other copies (%d mirrored), best-scoring on %d\n",
              src, plate_.instances[src].transform.is_reflection() ? "mirrored" : "proper", found, same_type_copies, mirrored, best);
}

// Line matching from every base of one glyph copy: how many other copies does each base find
// with the true transform? (Bases are not perfectly repeatable across copies, so not every
// base can succeed; most must.)
TEST_P(InnerLoopMatchTest, MatchingFromEachBaseFindsTheTrueTransforms) {
  const auto [noise, seed] = GetParam();
  Build(noise, static_cast<std::uint64_t>(seed));
  InnerLoopOptions o;
  o.min_match_score = 8;
  const LineFeatures view = View();
  LineMatcher matcher(view, o);
  const std::vector<std::uint32_t> all = AllBases();
  const int src = 0;  // copy 0 is type 0 and mirrored
  int bases_on_src = 0, good_bases = 0;
  std::vector<int> histogram(4, 0);
  for (std::uint32_t b = 0; b < features_.bases.size(); ++b) {
    if (InstanceAt(features_.bases[b].corner) != src) continue;
    ++bases_on_src;
    const LineSymmetryCandidate c = matcher.MatchAll(b, all, 1);
    std::map<int, bool> ok;
    for (const LineMatch& m : c.matches) {
      const int dst = InstanceAt(features_.bases[m.base].corner);
      if (dst < 0 || dst == src || plate_.instances[dst].type != plate_.instances[src].type) continue;
      const RigidTransform truth = plate_.instances[dst].transform * plate_.instances[src].transform.Inverse();
      const Eigen::Vector3d p = plate_.instances[src].transform.Apply(Eigen::Vector3d(0, 0, 0.05));
      ok[dst] = ok[dst] || (m.transform.is_reflection() == truth.is_reflection() && truth.RotationAngleTo(m.transform) < M_PI / 180.0 &&
                            (truth.Apply(p) - m.transform.Apply(p)).norm() < 0.01);
    }
    int n = 0;
    for (const auto& [d, good] : ok) n += good ? 1 : 0;
    ++histogram[std::min(n, 3)];
    good_bases += n >= 2 ? 1 : 0;
  }
  std::printf("bases on copy 0: %d; finding 0/1/2/3 copies: %d %d %d %d\n", bases_on_src, histogram[0], histogram[1], histogram[2], histogram[3]);
  ASSERT_GT(bases_on_src, 4);
  EXPECT_GE(static_cast<double>(good_bases) / bases_on_src, 0.5);
  EXPECT_GT(histogram[3], 0);
}

// Noise-free and at sigma = 0.5 eps_res (eps_res ~ 0.009 here), two scene layouts each.
INSTANTIATE_TEST_SUITE_P(NoiseAndLayout, InnerLoopMatchTest,
                         ::testing::Values(std::make_tuple(0.0, 5), std::make_tuple(0.0, 6), std::make_tuple(0.0045, 5),
                                           std::make_tuple(0.0045, 7)));

TEST_F(InnerLoopTest, SameSeedSameCandidateForAnyThreadCount) {
  InnerLoopOptions o;
  o.trials = 24;
  o.min_match_score = 8;
  o.seed = 4;
  LineSymmetryCandidate a, b;
  ThreadLimit(1).Run([&] { a = *RunInnerLoop(View(), o); });
  ThreadLimit(2).Run([&] { b = *RunInnerLoop(View(), o); });
  EXPECT_EQ(a.base0, b.base0);
  EXPECT_EQ(a.trial, b.trial);
  ASSERT_EQ(a.matches.size(), b.matches.size());
  for (std::size_t i = 0; i < a.matches.size(); ++i) {
    EXPECT_EQ(a.matches[i].base, b.matches[i].base);
    EXPECT_TRUE(a.matches[i].transform.matrix().isApprox(b.matches[i].transform.matrix(), 1e-12));
  }
}

// Usable flag 2: a base stays a target B1..Bn but is never drawn as B0.
TEST_F(InnerLoopTest, TargetOnlyBasesAreMatchedButNeverDrawn) {
  InnerLoopOptions o;
  o.trials = 16;
  o.min_match_score = 8;
  const LineFeatures view = View();
  const LineMatcher matcher(view, o);
  // The B0 of an unrestricted run, the only base that may be drawn; every other is a target.
  const LineSymmetryCandidate free = *RunInnerLoop(matcher, 3, {});
  ASSERT_FALSE(free.matches.empty());
  std::vector<char> flags(features_.bases.size(), 2);
  flags[free.base0] = 1;
  const LineSymmetryCandidate only = *RunInnerLoop(matcher, 3, flags);
  EXPECT_EQ(only.base0, free.base0);
  EXPECT_EQ(only.matches.size(), free.matches.size());  // its targets are all still there
  // Without a drawable base there is no candidate.
  flags[free.base0] = 2;
  EXPECT_TRUE(RunInnerLoop(matcher, 3, flags)->matches.empty());
}

TEST_F(InnerLoopTest, RejectsBadOptions) {
  InnerLoopOptions o;
  o.trials = 0;
  EXPECT_EQ(RunInnerLoop(View(), o).status().code(), StatusCode::kInvalidArgument);
  o = {};
  o.min_segment_weight = 1.5;
  EXPECT_EQ(RunInnerLoop(View(), o).status().code(), StatusCode::kInvalidArgument);
  o = {};
  o.max_growth_segments = 2;
  EXPECT_EQ(RunInnerLoop(View(), o).status().code(), StatusCode::kInvalidArgument);
  o = {};
  o.icl_max_samples = 3;
  EXPECT_EQ(RunInnerLoop(View(), o).status().code(), StatusCode::kInvalidArgument);
  o = {};
  o.icl_base_samples = 5;
  EXPECT_EQ(RunInnerLoop(View(), o).status().code(), StatusCode::kInvalidArgument);
  for (const double tol : {0.0, 31.0}) {
    o = {};
    o.exact_angle_tolerance_deg = tol;
    EXPECT_EQ(o.Validate().message(), "InnerLoopOptions.exact_angle_tolerance_deg must be in (0, 30]") << tol;
    o = {};
    o.exact_normal_tolerance_deg = tol;
    EXPECT_EQ(o.Validate().message(), "InnerLoopOptions.exact_normal_tolerance_deg must be in (0, 30]") << tol;
  }
  o = {};
  o.preempt_keep = 0;
  EXPECT_EQ(RunInnerLoop(View(), o).status().code(), StatusCode::kInvalidArgument);
  o.preempt_sample = 0;  // off: preempt_keep plays no part
  EXPECT_TRUE(RunInnerLoop(View(), o).ok());
}

// The growth cap: a capped growth scores at most the cap (each segment weighs <= 1), less than
// the uncapped one where that matched more segments, and still finds the match.
TEST_F(InnerLoopTest, GrowthCapBoundsTheMatchedSegments) {
  InnerLoopOptions uncapped;
  uncapped.min_match_score = 8;
  uncapped.max_growth_segments = 0;
  InnerLoopOptions capped = uncapped;
  capped.max_growth_segments = 12;
  const LineFeatures view = View();
  const LineMatcher a(view, uncapped), b(view, capped);
  const std::vector<std::uint32_t> all = AllBases();
  std::size_t checked = 0;
  for (std::uint32_t b0 = 0; b0 < features_.bases.size() && checked < 5; ++b0) {
    const LineSymmetryCandidate full = a.MatchAll(b0, all, 1);
    if (full.matches.empty()) continue;
    const LineMatch& m = full.matches.front();
    const double capped_score = b.Score(b0, m.transform);
    const double full_score = a.Score(b0, m.transform);
    if (m.segments.size() <= 12) continue;
    ++checked;
    EXPECT_LT(capped_score, full_score);
    EXPECT_LE(capped_score, 12.0 + 1e-9);  // each segment weighs at most 1
    EXPECT_GT(capped_score, 0.0);
  }
  EXPECT_GT(checked, 0u);
}

// Exact mesh lines: an asymmetric glyph in four copies on a plate (rotated, one mirrored), as a
// mesh. From a base on the first copy, the exact path (no ICL before the first growth, line
// normals in the descriptor) finds every copy's transform, mirrored ones included.
TEST(InnerLoopExactTest, ExactLinesFindEveryCopyWithItsTransform) {
  eval::LabelledMesh scene;
  scene.AddQuad({-1, -1, 0}, {3, -1, 0}, {3, 3, 0}, {-1, 3, 0}, RigidTransform(), -1);
  const std::vector<std::string> glyph = {"###", "#..", "##.", "#.."};
  std::vector<RigidTransform> placements;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.4 + 1.3 * k, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d lin = k == 3 ? Eigen::Matrix3d(rot * Eigen::Vector3d(-1, 1, 1).asDiagonal()) : rot;
    placements.push_back(RigidTransform::Orthonormalized(lin, Eigen::Vector3d(0.2 + (k % 2) * 1.6, 0.4 + (k / 2) * 1.6, 0)));
    scene.AddPixelGlyph(glyph, 0.1, 0.05, placements.back(), k);
  }
  ScanData in;
  in.mesh = scene.mesh;
  auto r = RunFeatures(std::move(in), {.seed = 2});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->exact_lines);
  const Bounds box = ComputeBounds(r->cloud.positions);
  const LineFeatures thesis{r->lines, r->graph, r->bases, r->epsilon_res.value, r->epsilon_feat, box.diagonal(), false};
  const LineFeatures exact{r->lines, r->graph, r->bases, r->epsilon_res.value, r->epsilon_feat, box.diagonal(), true};
  InnerLoopOptions o;
  o.min_match_score = 4;
  o.preempt_sample = 0;
  const LineMatcher thesis_matcher(thesis, o), exact_matcher(exact, o);
  std::vector<std::uint32_t> all(r->bases.size());
  for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  const RigidTransform to_first = placements[0].Inverse();
  std::size_t checked = 0;
  for (std::uint32_t b0 = 0; b0 < r->bases.size() && checked < 4; ++b0) {
    // A base on copy 0's top (a glyph corner, not the plate's border).
    const Eigen::Vector3d local = to_first.Apply(r->bases[b0].corner.cast<double>());
    if (local.z() < 0.04 || local.x() < -0.01 || local.x() > 0.31 || local.y() > 0.01 || local.y() < -0.41) continue;
    const LineSymmetryCandidate c = exact_matcher.MatchAll(b0, all, 1);
    const LineSymmetryCandidate t = thesis_matcher.MatchAll(b0, all, 1);
    EXPECT_FALSE(t.matches.empty());
    ++checked;
    // Every other copy is matched with its true transform: placement_k * placement_0^-1.
    for (int k = 1; k < 4; ++k) {
      const RigidTransform truth = placements[k] * to_first;
      bool found = false;
      for (const LineMatch& m : c.matches)
        found |= (m.transform.matrix() - truth.matrix()).cwiseAbs().maxCoeff() < 1e-3 &&
                 m.transform.is_reflection() == (k == 3);
      EXPECT_TRUE(found) << "base " << b0 << " copy " << k;
    }
  }
  EXPECT_GT(checked, 0u);
}

// Align: from a predicted placement a few eps_res and a degree off a true match, ICL and growth
// return to the match (a predicted instance is aligned this way in CompleteInstances).
TEST_F(InnerLoopTest, AlignReturnsAPerturbedMatchToItsPlace) {
  InnerLoopOptions o;
  o.min_match_score = 8;
  const LineFeatures view = View();
  const LineMatcher matcher(view, o);
  const std::vector<std::uint32_t> all = AllBases();
  const double eps = features_.epsilon_res.value;
  std::size_t checked = 0;
  for (std::uint32_t b0 = 0; b0 < features_.bases.size() && checked < 5; ++b0) {
    const LineSymmetryCandidate c = matcher.MatchAll(b0, all, 1);
    if (c.matches.empty() || c.matches.front().score < 20) continue;
    const LineMatch& m = c.matches.front();
    const Eigen::Vector3d corner = features_.bases[b0].corner.cast<double>();
    const Eigen::Matrix3d tilt = Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    // Rotate about the target corner and shift by 3 eps_res.
    const Eigen::Vector3d at = m.transform.Apply(corner);
    const RigidTransform off = RigidTransform::Translation(at + Eigen::Vector3d(3 * eps, -2 * eps, 0)) *
                               RigidTransform::Orthonormalized(tilt, Eigen::Vector3d::Zero()) *
                               RigidTransform::Translation(-at) * m.transform;
    const LineMatch a = matcher.Align(b0, off);
    ++checked;
    EXPECT_LT((a.transform.Apply(corner) - at).norm(), eps) << "base " << b0;
    EXPECT_LT(a.transform.RotationAngleTo(m.transform), 0.5 * M_PI / 180.0) << "base " << b0;
    EXPECT_GT(a.score, 0.8 * m.score) << "base " << b0;
    EXPECT_GT(a.score, matcher.Score(b0, off)) << "base " << b0;  // the perturbed placement scores less
  }
  EXPECT_EQ(checked, 5u);
}

// The per-B0 cache: with every base usable it returns what MatchAll computes (no cap is
// reached on the plate); once some bases are visited it returns the same matches without
// theirs, rescored (eq. 4.3); and the result is the same whichever thread asked first.
TEST_F(InnerLoopTest, CachedMatchesAreMatchAllFilteredByUsableBases) {
  const LineFeatures view = View();
  const std::vector<std::uint32_t> all = AllBases();
  InnerLoopOptions o;
  o.min_match_score = 8;
  o.max_candidates_per_trial = all.size();  // no subset: the rng plays no part
  const LineMatcher plain(view, o);
  std::uint32_t b0 = 0;
  LineSymmetryCandidate direct;
  for (; b0 < all.size(); ++b0) {
    direct = plain.MatchAll(b0, all, 1);
    if (direct.matches.size() >= 3) break;
  }
  ASSERT_GE(direct.matches.size(), 3u) << "no base with 3 matches";
  std::vector<LineSymmetryCandidate> first(4);
  const LineMatcher cached(view, o);
  ThreadLimit(2).Run([&] {
    tbb::parallel_for(0, 4, [&](int t) { first[t] = cached.MatchAllCached(b0, all, {}); });
  });
  for (const auto& c : first) {
    ASSERT_EQ(c.matches.size(), direct.matches.size());
    for (std::size_t i = 0; i < c.matches.size(); ++i) {
      EXPECT_EQ(c.matches[i].base, direct.matches[i].base);
      EXPECT_TRUE(c.matches[i].transform.matrix().isApprox(direct.matches[i].transform.matrix(), 1e-12));
    }
    EXPECT_DOUBLE_EQ(c.score, direct.score);
  }
  std::vector<char> usable(all.size(), 1);
  usable[direct.matches[0].base] = 0;  // visited since
  const LineSymmetryCandidate later = cached.MatchAllCached(b0, all, usable);
  ASSERT_EQ(later.matches.size(), direct.matches.size() - 1);
  double sum = 0;
  for (std::size_t i = 0; i < later.matches.size(); ++i) {
    EXPECT_EQ(later.matches[i].base, direct.matches[i + 1].base);
    sum += later.matches[i].score;
  }
  const double n = static_cast<double>(later.matches.size() + 1);
  EXPECT_NEAR(later.score, sum / static_cast<double>(later.matches.size()) * n * n, 1e-9);
}

// Pre-emptive trials: the estimate from a sample of B0's candidates scales the sample's matches
// to all candidates (eq. 4.3 on the scaled count), so it lands near the full score, not at the
// sample's own (n/s times fewer instances); once B0 is matched in full it is exact.
TEST_F(InnerLoopTest, EstimateFromASampleScalesToAllCandidates) {
  const LineFeatures view = View();
  const std::vector<std::uint32_t> all = AllBases();
  InnerLoopOptions o;
  o.min_match_score = 8;
  o.preempt_sample = 6;
  const LineMatcher matcher(view, o);
  double log_ratio = 0;
  std::size_t sampled = 0;
  for (std::uint32_t b0 = 0; b0 < all.size() && sampled < 40; ++b0) {
    const LineMatcher::Estimate e = matcher.EstimateCached(b0, all, {});
    const LineSymmetryCandidate full = matcher.MatchAllCached(b0, all, {});
    const LineMatcher::Estimate after = matcher.EstimateCached(b0, all, {});
    EXPECT_TRUE(after.exact);
    EXPECT_DOUBLE_EQ(after.score, full.score);
    if (e.exact) {
      EXPECT_DOUBLE_EQ(e.score, full.score) << "base " << b0;  // the sample was every candidate
      continue;
    }
    if (full.matches.size() < 4 || !(e.score > 0)) continue;
    log_ratio += std::log(e.score / full.score);
    ++sampled;
  }
  ASSERT_GE(sampled, 10u) << "too few bases with more candidates than the sample";
  const double ratio = std::exp(log_ratio / static_cast<double>(sampled));  // geometric mean
  std::printf("estimate / full score, geometric mean over %zu bases: %.3f\n", sampled, ratio);
  EXPECT_GT(ratio, 0.4);
  EXPECT_LT(ratio, 2.5);
}

// The loop with pre-emption matches its winner in full (the same matches as MatchAll), scores
// close to the loop without it, and gives the same result on 1 and 2 threads.
TEST_F(InnerLoopTest, PreemptiveTrialsMatchTheWinnerInFull) {
  const LineFeatures view = View();
  const std::vector<std::uint32_t> all = AllBases();
  InnerLoopOptions full_o;
  full_o.min_match_score = 8;
  full_o.preempt_sample = 0;
  InnerLoopOptions pre_o = full_o;
  pre_o.preempt_sample = 4;
  pre_o.preempt_keep = 8;
  auto full = RunInnerLoop(view, full_o);
  ASSERT_TRUE(full.ok());
  std::vector<LineSymmetryCandidate> pre(2);
  for (int threads : {1, 2}) {
    ThreadLimit(threads).Run([&] {
      auto r = RunInnerLoop(view, pre_o);
      ASSERT_TRUE(r.ok());
      pre[threads - 1] = *r;
    });
  }
  ASSERT_FALSE(pre[0].matches.empty());
  EXPECT_EQ(pre[0].base0, pre[1].base0);
  EXPECT_EQ(pre[0].trial, pre[1].trial);
  EXPECT_DOUBLE_EQ(pre[0].score, pre[1].score);
  const LineMatcher plain(view, pre_o);
  const LineSymmetryCandidate direct = plain.MatchAll(pre[0].base0, all, 0);
  EXPECT_EQ(pre[0].matches.size(), direct.matches.size());
  EXPECT_DOUBLE_EQ(pre[0].score, direct.score);
  std::printf("best score with pre-emption %.1f (%zu matches), without %.1f (%zu matches)\n", pre[0].score,
              pre[0].matches.size(), full->score, full->matches.size());
  EXPECT_GT(pre[0].score, 0.5 * full->score);
}

}  // namespace
}  // namespace symscan
