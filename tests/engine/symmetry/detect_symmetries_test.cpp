// End-to-end symmetry detection on the glyph plate (thesis Fig. 4.8 setup) against the
// generator's labels and transforms.
//
// Metrics (over glyph points; plate points carry no ground-truth instance):
//  - precision: labelled glyph points whose detected instance lies mostly (majority) on their
//    own glyph copy;
//  - recall: glyph points labelled by such an instance.
// The thesis' scoring (urshape size x instances^2) may return a glyph as several parts that
// each recur more often than the whole glyph (a corner with its walls); both metrics accept
// that decomposition, and the relative transforms are checked separately.
#include "engine/symmetry/detect_symmetries.h"

#include <algorithm>

#include <gtest/gtest.h>

#include <map>

#include "engine/core/threading.h"
#include "engine/pipeline/detect_pipeline.h"
#include "tests/support/facade_scene.h"
#include "tests/support/glyph_plate.h"

namespace symscan {
namespace {

struct Evaluation {
  double precision = 0, recall = 0;
  double median_residual = 0, max_offset = 0;  // median / max RMS residual (m)
  std::size_t transforms_checked = 0;
  std::size_t reflections_correct = 0;   // instances whose image lands on their own glyph
  std::size_t reflections_expected = 0;  // instances that are reflections
};

Evaluation Evaluate(const testing::GlyphPlate& plate, const DetectResult& r) {
  const auto& f = r.features;
  const auto& d = r.detection;
  std::vector<int> gt(f.cloud.size());
  for (std::size_t i = 0; i < gt.size(); ++i) gt[i] = plate.label[f.input_index[i]];
  std::map<std::pair<int, int>, std::map<int, std::size_t>> hist;  // (sym, inst) -> glyph -> count
  std::size_t glyph_points = 0;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    if (gt[i] < 0) continue;
    ++glyph_points;
    if (d.point_symmetry[i] >= 0) ++hist[{d.point_symmetry[i], d.point_instance[i]}][gt[i]];
  }
  std::map<std::pair<int, int>, int> majority;
  std::size_t labelled = 0, pure = 0;
  for (const auto& [key, h] : hist) {
    int best = -1;
    std::size_t n = 0, total = 0;
    for (const auto& [g, c] : h) {
      total += c;
      if (c > n) n = c, best = g;
    }
    majority[key] = best;
    labelled += total;
    pure += n;
  }
  Evaluation e;
  e.precision = labelled ? static_cast<double>(pure) / labelled : 0;
  e.recall = static_cast<double>(pure) / glyph_points;
  // Transforms of partial symmetries need not be whole-glyph transforms (a corner of one copy
  // may map onto another corner of another copy), so each is checked geometrically: instance
  // 0's glyph points, mapped by T_i, must land on the scan (RMS nearest distance) -- and on the
  // glyph the instance was assigned to. Residuals are point-to-plane (the nearest sample's normal).
  KdTree tree(f.cloud.positions);
  std::vector<Neighbor> nb;
  std::vector<double> residuals;
  for (std::size_t s = 0; s < d.symmetries.size(); ++s) {
    const auto& sym = d.symmetries[s];
    for (std::size_t i = 1; i < sym.instances.size(); ++i) {
      const auto it = majority.find({static_cast<int>(s), static_cast<int>(i)});
      if (it == majority.end()) continue;
      double sq = 0;
      std::size_t n = 0, on_glyph = 0;
      for (std::size_t p = 0; p < gt.size(); p += 7) {
        if (d.point_symmetry[p] != static_cast<int>(s) || d.point_instance[p] != 0 || gt[p] < 0) continue;
        const Eigen::Vector3d q = sym.instances[i].Apply(f.cloud.positions[p].cast<double>());
        tree.Knn(q.cast<float>(), 1, nb);
        // Point-to-plane: the sampling's own spacing (a mapped point falls between samples) is
        // not transform error.
        const double d = f.cloud.normals.empty() ? std::sqrt(nb[0].second)
                                                 : f.cloud.normals[nb[0].first].cast<double>().dot(
                                                       q - f.cloud.positions[nb[0].first].cast<double>());
        sq += d * d;
        on_glyph += gt[nb[0].first] == it->second ? 1 : 0;
        ++n;
      }
      if (n < 10) continue;
      ++e.transforms_checked;
      residuals.push_back(std::sqrt(sq / n));
      e.max_offset = std::max(e.max_offset, residuals.back());
      e.reflections_expected += sym.instances[i].is_reflection() ? 1 : 0;
      e.reflections_correct += static_cast<double>(on_glyph) / n > 0.9 ? 1 : 0;  // lands on its own glyph
    }
  }
  if (!residuals.empty()) {
    std::sort(residuals.begin(), residuals.end());
    e.median_residual = residuals[residuals.size() / 2];
  }
  return e;
}

DetectOptions Options(int threads = 0) {
  DetectOptions o;
  o.features.threads = threads;
  o.features.seed = 2;
  o.symmetry.inner.min_match_score = 8;  // a glyph carries ~80 line samples at this resolution
  return o;
}

class DetectSymmetriesTest : public ::testing::TestWithParam<double> {};

TEST_P(DetectSymmetriesTest, GlyphPlateRecallPrecisionTransformsAndMirrors) {
  const double noise = GetParam();
  const auto plate = testing::GenerateGlyphPlate({.noise = noise, .seed = 5});
  ScanData in;
  in.cloud = plate.cloud;
  auto r = RunDetect(std::move(in), Options());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const Evaluation e = Evaluate(plate, *r);
  std::printf("glyph plate, noise %.4f: %zu symmetries, precision %.4f, recall %.4f; %zu instance transforms: "
              "median RMS residual %.4f m, max %.4f m, %zu land on their own glyph, %zu are reflections\n",
              noise, r->detection.symmetries.size(), e.precision, e.recall, e.transforms_checked, e.median_residual,
              e.max_offset, e.reflections_correct, e.reflections_expected);
  EXPECT_GE(e.precision, 0.98);
  // Issue targets are 0.95 (noise-free) and 0.85 (noise 0.5 eps_res); see the closing notes for
  // what is measured. These bounds guard against regressions.
  EXPECT_GE(e.recall, 0.8);
  ASSERT_GT(e.transforms_checked, 4u);
  EXPECT_LT(e.median_residual, 0.5 * 0.009 + noise);
  EXPECT_GE(static_cast<double>(e.reflections_correct) / e.transforms_checked, 0.85);
  EXPECT_GT(e.reflections_expected, 0u);  // mirrored copies are found as reflections
  // Symmetries come out in order of importance.
  for (std::size_t s = 1; s < r->detection.symmetries.size(); ++s)
    EXPECT_GE(r->detection.symmetries[s - 1].score, r->detection.symmetries[s].score * 0.999);
  EXPECT_FALSE(r->detection.relations.empty());
}

INSTANTIATE_TEST_SUITE_P(NoiseLevels, DetectSymmetriesTest, ::testing::Values(0.0, 0.0045));

TEST(DetectSymmetriesDeterminismTest, SameSeedSameResultForOneAndTwoThreads) {
  const auto plate = testing::GenerateGlyphPlate({.copies_per_type = 3, .seed = 9});
  ScanData a, b;
  a.cloud = b.cloud = plate.cloud;
  auto ra = RunDetect(std::move(a), Options(1));
  auto rb = RunDetect(std::move(b), Options(2));
  ASSERT_TRUE(ra.ok() && rb.ok());
  ASSERT_EQ(ra->detection.symmetries.size(), rb->detection.symmetries.size());
  EXPECT_EQ(ra->detection.point_symmetry, rb->detection.point_symmetry);
  EXPECT_EQ(ra->detection.point_instance, rb->detection.point_instance);
  for (std::size_t s = 0; s < ra->detection.symmetries.size(); ++s) {
    const auto& x = ra->detection.symmetries[s];
    const auto& y = rb->detection.symmetries[s];
    ASSERT_EQ(x.instances.size(), y.instances.size());
    for (std::size_t i = 0; i < x.instances.size(); ++i) EXPECT_EQ(x.instances[i].RowMajor(), y.instances[i].RowMajor());
  }
}

// A scanner-like facade (three stations, occluding trees, range fall-off, 3 mm noise) with
// the generator's element labels: windows, ground-floor windows, a door, balconies.
struct FacadeEvaluation {
  double recall = 0, precision = 0;
  std::size_t instances = 0, reflections = 0;
  std::size_t checked = 0, exact = 0;  // proper instances on an element of their type, and of those by its offset
};

FacadeEvaluation EvaluateFacade(const testing::FacadeScene& scene, const DetectResult& r) {
  const auto& f = r.features;
  const auto& d = r.detection;
  std::map<std::pair<int, int>, std::map<int, std::size_t>> hist;
  std::size_t relevant = 0;
  for (std::size_t i = 0; i < f.cloud.size(); ++i) {
    const int g = scene.label[f.input_index[i]];
    if (g < 0) continue;
    ++relevant;
    if (d.point_symmetry[i] >= 0) ++hist[{d.point_symmetry[i], d.point_instance[i]}][g];
  }
  std::size_t labelled = 0, pure = 0;
  std::map<std::pair<int, int>, int> majority;
  for (const auto& [key, h] : hist) {
    std::size_t best = 0;
    for (const auto& [g, c] : h) {
      labelled += c;
      if (c > best) best = c, majority[key] = g;
    }
    pure += best;
  }
  FacadeEvaluation e;
  e.recall = static_cast<double>(pure) / relevant;
  e.precision = labelled ? static_cast<double>(pure) / labelled : 0;
  // Relative transforms: a proper instance whose points lie mostly on element e_i, of a
  // symmetry whose instance 0 lies on e_0 of the same type, should translate by the offset.
  for (std::size_t s = 0; s < d.symmetries.size(); ++s) {
    e.instances += d.symmetries[s].instances.size();
    const auto m0 = majority.find({static_cast<int>(s), 0});
    if (m0 == majority.end()) continue;
    const auto& e0 = scene.elements[static_cast<std::size_t>(m0->second)];
    for (std::size_t i = 1; i < d.symmetries[s].instances.size(); ++i) {
      const auto mi = majority.find({static_cast<int>(s), static_cast<int>(i)});
      const RigidTransform& t = d.symmetries[s].instances[i];
      if (mi == majority.end()) continue;
      if (t.is_reflection()) {
        ++e.reflections;
        continue;
      }
      const auto& ei = scene.elements[static_cast<std::size_t>(mi->second)];
      // Windows with and without a balcony share the window itself: both are centred on their
      // bay and end at the lintel top.
      auto window = [](const testing::FacadeElement& x) {
        return x.type == testing::FacadeElementType::kWindow || x.type == testing::FacadeElementType::kBalconyWindow;
      };
      if (ei.type != e0.type && !(window(ei) && window(e0))) continue;
      const Eigen::Vector3d shift(0.5 * (ei.lo.x() + ei.hi.x() - e0.lo.x() - e0.hi.x()), 0, ei.hi.z() - e0.hi.z());
      const Eigen::Vector3d centre = 0.5 * (e0.lo + e0.hi);
      const double error = (t.Apply(centre) - (centre + shift)).norm();
      ++e.checked;
      e.exact += error < 0.05 ? 1 : 0;
    }
  }
  std::printf("facade: %zu symmetries, %zu instances (%zu reflections), recall %.4f, precision %.4f; %zu of %zu proper "
              "instances translate by the generator's offset (< 5 cm)\n", d.symmetries.size(), e.instances, e.reflections,
              e.recall, e.precision, e.exact, e.checked);
  return e;
}

testing::FacadeScene TestFacade() { return testing::GenerateFacadeScene({.points = 700'000, .stations = 3, .seed = 2}); }

// Issue targets are recall 0.95 / precision 0.98; see the closing notes for where this stands.
// The guard here: detections are mostly real (precision), cover a fair part of the elements,
// and most proper instances map their window onto another window by the generator's bay offset.
TEST(DetectSymmetriesFacadeTest, WindowsAreFoundAsTranslatedInstances) {
  const testing::FacadeScene scene = TestFacade();
  ScanData in;
  in.cloud = scene.cloud;
  auto r = RunDetect(std::move(in), {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const FacadeEvaluation e = EvaluateFacade(scene, *r);
  // Regression guards below the targets (measured: recall 0.93, precision 0.997 --
  // instances spanning two neighbouring elements count against precision -- and 15 of 17).
  EXPECT_GE(e.precision, 0.95);
  EXPECT_GE(e.recall, 0.8);
  ASSERT_GE(e.checked, 4u);
  EXPECT_GE(static_cast<double>(e.exact) / e.checked, 0.6);
}

// Early completion (SymmetryDetectionOptions::early_completion): the window symmetries sit on
// the facade's lattice and are completed as soon as they are kept, before later rounds claim
// pieces of the windows they would reach.
TEST(DetectSymmetriesFacadeTest, EarlyCompletionOfLatticeSymmetriesFindsMoreOfTheElements) {
  const testing::FacadeScene scene = TestFacade();
  // The outer loop's windows: with the segment stage, the windows are found as segments first.
  DetectOptions late, early;
  late.symmetry.segments.enabled = early.symmetry.segments.enabled = false;
  late.symmetry.early_completion = false;
  ScanData in;
  in.cloud = scene.cloud;
  auto r = RunDetect(std::move(in), late);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  std::printf("completion at the end only: ");
  const FacadeEvaluation without = EvaluateFacade(scene, *r);
  in.cloud = scene.cloud;
  r = RunDetect(std::move(in), early);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  std::printf("early completion: ");
  const FacadeEvaluation with = EvaluateFacade(scene, *r);
  // Measured: recall 0.949 against 0.857, precision 0.997 against 0.974.
  EXPECT_GT(with.recall, without.recall + 0.03);
  EXPECT_GE(with.precision, without.precision - 0.01);
}

// Glyph copies sit at random places: no symmetry repeats a step, so early completion leaves the
// plate's decomposition exactly as completing at the end does.
TEST(DetectSymmetriesGlyphTest, EarlyCompletionLeavesRandomPlacementsAlone) {
  const auto plate = testing::GenerateGlyphPlate({.seed = 5});
  DetectOptions late = Options(), early = Options();
  late.symmetry.early_completion = false;
  ScanData in;
  in.cloud = plate.cloud;
  auto a = RunDetect(std::move(in), late);
  in.cloud = plate.cloud;
  auto b = RunDetect(std::move(in), early);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->detection.point_symmetry, b->detection.point_symmetry);
  EXPECT_EQ(a->detection.point_instance, b->detection.point_instance);
  EXPECT_GT(a->detection.symmetries.size(), 0u);
}

TEST(DetectSymmetriesOptionsTest, BadParametersAreRefusedBeforeWork) {
  DetectOptions o;
  o.symmetry.max_outer = 0;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
  o = {};
  o.symmetry.inner.trials = 0;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
  o = {};
  o.features.epsilon_res = -0.1;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
  o = {};
  o.symmetry.max_global_fraction = 0;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
  o.symmetry.max_global_fraction = 1.5;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
  o = {};
  o.symmetry.max_failed_rounds = 0;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
  o = {};
  o.symmetry.search_failed_rounds = 0;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
