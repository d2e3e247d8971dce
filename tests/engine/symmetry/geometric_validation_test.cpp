// Geometric validation (thesis 4.4) with the generators' true transforms: the glyph plate and a facade.
#include "engine/symmetry/geometric_validation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "tests/support/facade_scene.h"
#include "tests/support/glyph_plate.h"

namespace symscan {
namespace {

class ValidationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    plate_ = testing::GenerateGlyphPlate({.copies_per_type = 4, .mirrored_per_type = 1, .noise = 0.002, .seed = 5});
    tree_ = std::make_unique<KdTree>(plate_.cloud.positions);
    for (std::size_t g = 0; g < plate_.instances.size(); ++g)
      if (plate_.instances[g].type == 0) copies_.push_back(static_cast<int>(g));
  }
  // Transforms from copy copies_[0] to every other copy of the same glyph.
  std::vector<RigidTransform> TrueTransforms() const {
    std::vector<RigidTransform> t;
    const RigidTransform inv0 = plate_.instances[copies_[0]].transform.Inverse();
    for (std::size_t i = 1; i < copies_.size(); ++i) t.push_back(plate_.instances[copies_[i]].transform * inv0);
    return t;
  }
  Eigen::Vector3d Reference() const {
    return plate_.instances[copies_[0]].transform.Apply(Eigen::Vector3d(0, 0, 0.1));  // centre of the top face
  }
  testing::GlyphPlate plate_;
  std::unique_ptr<KdTree> tree_;
  std::vector<int> copies_;
};

TEST_F(ValidationTest, TrueTransformsRecoverEveryCopyDisjointly) {
  auto v = ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), TrueTransforms(), 0.009, {});
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  ASSERT_EQ(v->instances.size(), copies_.size());
  std::size_t glyph_points = 0, recalled = 0, labelled_glyph = 0, correct = 0, other_type_labelled = 0, other_type = 0;
  for (std::size_t p = 0; p < plate_.cloud.size(); ++p) {
    const int g = plate_.label[p];
    const int inst = v->point_instance[p];
    if (g >= 0 && plate_.instances[g].type != 0) {
      ++other_type;
      other_type_labelled += inst >= 0 ? 1 : 0;
      continue;
    }
    if (g >= 0) {
      ++glyph_points;
      if (inst >= 0 && copies_[inst] == g) ++recalled;
    }
    if (inst >= 0 && g >= 0) {
      ++labelled_glyph;
      correct += copies_[inst] == g ? 1 : 0;
    }
  }
  for (std::size_t i = 0; i < copies_.size(); ++i) {
    std::size_t n = 0, hit = 0;
    for (std::size_t p = 0; p < plate_.cloud.size(); ++p)
      if (plate_.label[p] == copies_[i]) ++n, hit += v->point_instance[p] == static_cast<int>(i) ? 1 : 0;
    std::printf("  copy %d (%s%s): recall %.3f of %zu points\n", copies_[i], plate_.instances[copies_[i]].transform.is_reflection() ? "mirrored" : "proper",
                plate_.instances[copies_[i]].has_hole ? ", hole" : "", static_cast<double>(hit) / n, n);
  }
  const double recall = static_cast<double>(recalled) / glyph_points;
  const double precision = static_cast<double>(correct) / std::max<std::size_t>(1, labelled_glyph);
  std::printf("validation: recall %.3f precision %.3f, %zu urshape voxels, other glyph labelled %.3f\n", recall, precision,
              v->urshape_voxels, static_cast<double>(other_type_labelled) / other_type);
  EXPECT_GE(recall, 0.9);
  EXPECT_GE(precision, 0.98);
  EXPECT_LE(static_cast<double>(other_type_labelled) / other_type, 0.05);
  for (std::size_t i = 0; i < v->instances.size(); ++i) EXPECT_GT(v->instance_points[i], 1000u) << "instance " << i;
}

TEST_F(ValidationTest, WrongTransformsDoNotValidate) {
  auto truth = TrueTransforms();
  std::vector<RigidTransform> wrong;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (const auto& t : truth) wrong.push_back(*RigidTransform::FromLinearTranslation(t.linear() * r, t.translation()));
  auto v = ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), wrong, 0.009, {});
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  std::size_t glyph_points = 0, labelled = 0;
  for (std::size_t p = 0; p < plate_.cloud.size(); ++p) {
    const int g = plate_.label[p];
    if (g < 0 || plate_.instances[g].type != 0) continue;
    ++glyph_points;
    labelled += v->point_instance[p] >= 0 ? 1 : 0;
  }
  EXPECT_LT(static_cast<double>(labelled) / glyph_points, 0.3);
}

// A line-matching candidate that also maps the glyph onto every copy of the other glyph type,
// which an earlier symmetry already owns (a city block: a window matched with windows already
// claimed). Those instances are holes at every seed voxel, more than 30 % of all, so without
// screening the urshape stays empty; seed screening drops exactly them.
TEST_F(ValidationTest, SeedScreeningDropsInstancesOnClaimedGeometry) {
  std::vector<RigidTransform> mixed = TrueTransforms();
  const RigidTransform inv0 = plate_.instances[copies_[0]].transform.Inverse();
  std::size_t other = 0;
  for (const auto& g : plate_.instances)
    if (g.type == 1) mixed.push_back(g.transform * inv0), ++other;
  std::vector<std::int32_t> claimed(plate_.cloud.size(), -1);
  for (std::size_t p = 0; p < claimed.size(); ++p)
    if (plate_.label[p] >= 0 && plate_.instances[plate_.label[p]].type == 1) claimed[p] = 7;
  ASSERT_GT(static_cast<double>(other), 0.3 * static_cast<double>(mixed.size() + 1));
  ValidationOptions off;
  off.seed_screen_fraction = 1;
  auto unscreened = ValidateSymmetry(plate_.cloud, *tree_, claimed, Reference(), mixed, 0.009, off);
  ASSERT_TRUE(unscreened.ok()) << unscreened.status().ToString();
  auto screened = ValidateSymmetry(plate_.cloud, *tree_, claimed, Reference(), mixed, 0.009, {});
  ASSERT_TRUE(screened.ok()) << screened.status().ToString();
  auto truth = ValidateSymmetry(plate_.cloud, *tree_, claimed, Reference(), TrueTransforms(), 0.009, {});
  ASSERT_TRUE(truth.ok()) << truth.status().ToString();
  std::printf("seed screening: %zu instances (%zu on claimed geometry): %zu urshape voxels unscreened, %zu screened "
              "(%zu instances), %zu with the true transforms only\n", mixed.size() + 1, other, unscreened->urshape_voxels,
              screened->urshape_voxels, screened->instances.size(), truth->urshape_voxels);
  EXPECT_EQ(unscreened->urshape_voxels, 0u);
  ASSERT_EQ(screened->instances.size(), copies_.size());
  for (std::size_t i = 1; i < copies_.size(); ++i) {
    EXPECT_LT((screened->instances[i].Apply(Reference()) - truth->instances[i].Apply(Reference())).norm(), 1e-9);
  }
  EXPECT_EQ(screened->urshape_voxels, truth->urshape_voxels);
  EXPECT_EQ(screened->instance_points, truth->instance_points);
}

TEST_F(ValidationTest, ClaimedPointsAreNeverReassigned) {
  std::vector<std::int32_t> claimed(plate_.cloud.size(), -1);
  for (std::size_t p = 0; p < claimed.size(); ++p)
    if (plate_.label[p] == copies_[1]) claimed[p] = 7;  // an earlier symmetry owns copy 1
  auto v = ValidateSymmetry(plate_.cloud, *tree_, claimed, Reference(), TrueTransforms(), 0.009, {});
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  for (std::size_t p = 0; p < claimed.size(); ++p) {
    if (claimed[p] >= 0) {
      EXPECT_EQ(v->point_instance[p], -1);
    }
  }
}

// The free-point trees (ValidationIndex::free_tree) change how fits find their points, not
// which: the validation is the same, hole and kClaimed verdicts included.
TEST_F(ValidationTest, FreePointTreesGiveTheSameValidation) {
  std::vector<std::int32_t> claimed(plate_.cloud.size(), -1);
  for (std::size_t p = 0; p < claimed.size(); ++p)
    if (plate_.label[p] == copies_[1] || (plate_.label[p] >= 0 && plate_.instances[plate_.label[p]].type == 1)) claimed[p] = 7;
  const std::vector<RigidTransform> truth = TrueTransforms();
  std::vector<RigidTransform> mixed = truth;
  const RigidTransform inv0 = plate_.instances[copies_[0]].transform.Inverse();
  for (const auto& g : plate_.instances)
    if (g.type == 1) mixed.push_back(g.transform * inv0);
  auto index = BuildValidationIndex(plate_.cloud, *tree_, {}, 0.009, 3);
  ASSERT_TRUE(index.ok()) << index.status().ToString();
  std::vector<ValidatedSymmetry> before;
  for (const std::vector<RigidTransform>* t : {&truth, static_cast<const std::vector<RigidTransform>*>(&mixed)}) {
    auto v = ValidateSymmetry(**index, claimed, Reference(), *t, 0.009, {});
    ASSERT_TRUE(v.ok()) << v.status().ToString();
    before.push_back(std::move(v).value());
  }
  auto rebuilt = RefreshFreePoints(**index, claimed, 0.2);
  ASSERT_TRUE(rebuilt.ok()) << rebuilt.status().ToString();
  ASSERT_TRUE(*rebuilt);
  ASSERT_NE((*index)->free_tree, nullptr);
  EXPECT_LT((*index)->free_points.size(), plate_.cloud.size());
  // Claims made after the refresh are still honoured (the trees hold a superset of the free points).
  std::size_t late = 0;
  for (std::size_t p = 0; p < claimed.size(); ++p)
    if (claimed[p] < 0 && plate_.label[p] == copies_[2]) claimed[p] = 8, ++late;
  ASSERT_GT(late, 0u);
  std::size_t case_index = 0;
  for (const std::vector<RigidTransform>* t : {&truth, static_cast<const std::vector<RigidTransform>*>(&mixed)}) {
    auto after = ValidateSymmetry(**index, claimed, Reference(), *t, 0.009, {});
    ASSERT_TRUE(after.ok()) << after.status().ToString();
    // The same claims without the trees: a fresh index.
    auto plain_index = BuildValidationIndex(plate_.cloud, *tree_, {}, 0.009, 3);
    ASSERT_TRUE(plain_index.ok());
    auto plain = ValidateSymmetry(**plain_index, claimed, Reference(), *t, 0.009, {});
    ASSERT_TRUE(plain.ok()) << plain.status().ToString();
    EXPECT_GT(plain->urshape_voxels, 0u) << "case " << case_index;
    EXPECT_EQ(after->instances.size(), plain->instances.size()) << "case " << case_index;
    EXPECT_EQ(after->urshape_voxels, plain->urshape_voxels) << "case " << case_index;
    EXPECT_EQ(after->instance_points, plain->instance_points) << "case " << case_index;
    EXPECT_EQ(after->claimed_voxels, plain->claimed_voxels) << "case " << case_index;
    EXPECT_EQ(after->empty_voxels, plain->empty_voxels) << "case " << case_index;
    EXPECT_EQ(after->mismatch_voxels, plain->mismatch_voxels) << "case " << case_index;
    EXPECT_TRUE(after->point_instance == plain->point_instance) << "case " << case_index;
    for (std::size_t p = 0; p < claimed.size(); ++p)
      if (claimed[p] >= 0) {
        ASSERT_EQ(after->point_instance[p], -1);
      }
    ++case_index;
  }
  EXPECT_GT(before[1].claimed_voxels, 0u);  // the kClaimed verdict is exercised
}

TEST_F(ValidationTest, FreePointRefreshRebuildsOnlyPastTheFraction) {
  std::vector<std::int32_t> claimed(plate_.cloud.size(), -1);
  auto index = BuildValidationIndex(plate_.cloud, *tree_, {}, 0.009, 3);
  ASSERT_TRUE(index.ok());
  auto r = RefreshFreePoints(**index, claimed, 0.2);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(*r);  // nothing claimed
  for (std::size_t p = 0; p < claimed.size() / 2; ++p) claimed[p] = 1;
  r = RefreshFreePoints(**index, claimed, 0.2);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(*r);
  EXPECT_EQ((*index)->free_points.size(), claimed.size() - claimed.size() / 2);
  EXPECT_EQ((*index)->free_points.front(), claimed.size() / 2);
  claimed[claimed.size() / 2] = 1;  // one more: far below 20 % of the tree
  r = RefreshFreePoints(**index, claimed, 0.2);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(*r);
  std::vector<std::int32_t> other(plate_.cloud.size(), -1);
  EXPECT_EQ(RefreshFreePoints(**index, other, 0.2).status().code(), StatusCode::kInvalidArgument);
  std::vector<std::int32_t> short_claims(10, -1);
  EXPECT_EQ(RefreshFreePoints(**index, short_claims, 0.2).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(RefreshFreePoints(**index, claimed, 0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(RefreshFreePoints(**index, claimed, 1.5).status().code(), StatusCode::kInvalidArgument);
}

// Only non-flat urshape voxels are evidence (ValidationOptions::min_feature_voxels): a patch of
// bare plate maps onto bare plate under a shift, and is no symmetry.
TEST_F(ValidationTest, BarePlateUnderAShiftIsNoSymmetry) {
  std::vector<Eigen::Vector3f> glyph_points;
  for (std::size_t i = 0; i < plate_.cloud.size(); ++i)
    if (plate_.label[i] >= 0) glyph_points.push_back(plate_.cloud.positions[i]);
  const KdTree glyphs(glyph_points);
  // The plate point furthest from every glyph.
  std::vector<Neighbor> nb;
  float best = 0;
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < plate_.cloud.size(); i += 7) {
    if (plate_.label[i] >= 0) continue;
    glyphs.Knn(plate_.cloud.positions[i], 1, nb);
    if (!nb.empty() && nb[0].second > best) best = nb[0].second, reference = plate_.cloud.positions[i].cast<double>();
  }
  ASSERT_GT(std::sqrt(best), 0.3f);
  const std::vector<RigidTransform> shift = {RigidTransform::Translation({0.05, 0.03, 0})};
  auto v = ValidateSymmetry(plate_.cloud, *tree_, {}, reference, shift, 0.009, {});
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_EQ(v->instances.size(), 1u);
  EXPECT_EQ(CoveredPoints(*v), 0u);
  ValidationOptions thesis;
  thesis.min_feature_voxels = 0;
  thesis.min_feature_support = 0;
  auto t = ValidateSymmetry(plate_.cloud, *tree_, {}, reference, shift, 0.009, thesis);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->instances.size(), 2u);
  EXPECT_GT(CoveredPoints(*t), 0u);
}

// An instance whose glyph is missing from the scan (its voxels are holes, within the 30 % the
// thesis allows) matches only on the flat plate around it: it is dropped
// (ValidationOptions::min_feature_support), the others stay.
TEST_F(ValidationTest, AnInstanceWithoutItsFeaturesIsDropped) {
  const int missing = copies_[2];
  PointCloud cut;
  for (std::size_t i = 0; i < plate_.cloud.size(); ++i) {
    if (plate_.label[i] == missing) continue;
    cut.positions.push_back(plate_.cloud.positions[i]);
    cut.normals.push_back(plate_.cloud.normals[i]);
  }
  const KdTree tree(cut.positions);
  const auto transforms = TrueTransforms();  // to copies_[1], copies_[2], copies_[3]
  auto v = ValidateSymmetry(cut, tree, {}, Reference(), transforms, 0.009, {});
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_EQ(v->instances.size(), 3u);
  EXPECT_EQ(v->dropped_for_evidence, 1u);
  const Eigen::Vector3d gone = transforms[1].Apply(Reference());
  for (const auto& t : v->instances) EXPECT_GT((t.Apply(Reference()) - gone).norm(), 0.1);
  ValidationOptions thesis;
  thesis.min_feature_support = 0;
  auto t = ValidateSymmetry(cut, tree, {}, Reference(), transforms, 0.009, thesis);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->instances.size(), 4u);
}

TEST_F(ValidationTest, BadArguments) {
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), {}, 0.009, {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), TrueTransforms(), -1, {}).status().code(), StatusCode::kInvalidArgument);
  ValidationOptions o;
  o.max_outlier_fraction = 1.5;
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), TrueTransforms(), 0.009, o).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {1, 2}, Reference(), TrueTransforms(), 0.009, {}).status().code(), StatusCode::kInvalidArgument);
  o = {};
  o.max_flat_bridge = -1;
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), TrueTransforms(), 0.009, o).status().code(), StatusCode::kInvalidArgument);
}

// A 3 x 3 grid of plain windows (3 stations, no trees) at range noise `noise`.
testing::FacadeScene WindowGridScene(double noise) {
  return testing::GenerateFacadeScene({.points = 400'000, .floors = 3, .windows_per_floor = 3, .second_type = false,
                                       .balcony_fraction = 0, .cornice = false, .trees = 0, .stations = 3, .noise = noise,
                                       .seed = 3});
}

// The scene's plain windows and the true maps from the first window to the others.
void PlainWindows(const testing::FacadeScene& scene, std::vector<int>& windows, std::vector<RigidTransform>& transforms) {
  for (std::size_t e = 0; e < scene.elements.size(); ++e)
    if (scene.elements[e].type == testing::FacadeElementType::kWindow) windows.push_back(static_cast<int>(e));
  for (std::size_t i = 1; i < windows.size(); ++i)
    transforms.push_back(RigidTransform::Translation(scene.elements[windows[i]].offset - scene.elements[windows[0]].offset));
}

class WindowGrid : public ::testing::Test {
 protected:
  void SetUp() override {
    PlainWindows(scene, windows, transforms);
    ASSERT_EQ(windows.size(), 9u);
  }
  const testing::FacadeScene scene = WindowGridScene(0.002);
  const KdTree tree{scene.cloud.positions};
  std::vector<int> windows;
  std::vector<RigidTransform> transforms;
};
using ValidationFillTest = WindowGrid;
using ValidationFlatStepsTest = WindowGrid;

// Enclosed flat regions: a window pane lies further from the frame than max_flat_steps allows,
// so growing alone leaves it out; the fill adds it because the window's own urshape voxels
// (reveal creases, frame) bound it, while the wall around the windows, connected to every
// other window, stays out.
TEST_F(ValidationFillTest, WindowPanesAreFilledTheWallIsNot) {
  // Top-left corner of the first window's frame (the opening is 1.2 x 1.6 m, 0.9 m above the floor).
  const testing::FacadeElement& w0 = scene.elements[windows[0]];
  const double cx = 0.5 * (w0.lo.x() + w0.hi.x());
  const Eigen::Vector3d reference(cx - 0.64, -0.03, 0.9 + 1.6 + 0.04);
  struct Counts {
    double pane = 0, wall = 0;
  };
  auto run = [&](double fill) {
    ValidationOptions o;
    o.fill_max_ratio = fill;
    o.noise = 0.002;
    auto v = ValidateSymmetry(scene.cloud, tree, {}, reference, transforms, 0.012, o);
    EXPECT_TRUE(v.ok()) << v.status().ToString();
    Counts c;
    if (!v.ok()) return c;
    std::size_t pane = 0, pane_hit = 0, wall = 0, wall_hit = 0;
    for (std::size_t p = 0; p < scene.cloud.size(); ++p) {
      const bool hit = v->point_instance[p] >= 0;
      if (scene.label[p] < 0) {
        ++wall, wall_hit += hit;
      } else if (scene.cloud.positions[p].y() > 0.2f) {  // pane at y = 0.25 (recess depth)
        ++pane, pane_hit += hit;
      }
    }
    c.pane = static_cast<double>(pane_hit) / pane;
    c.wall = static_cast<double>(wall_hit) / wall;
    std::printf("fill_max_ratio %.1f: %zu urshape voxels (%zu filled), pane points labelled %.3f, wall points %.3f\n", fill,
                v->urshape_voxels, v->filled_voxels, c.pane, c.wall);
    return c;
  };
  const Counts without = run(0.0);
  const Counts with = run(2.0);
  EXPECT_GT(with.pane, 0.9);
  EXPECT_GT(with.pane, without.pane + 0.1);
  EXPECT_LT(with.wall, without.wall + 0.02);
}

// Flat steps beside claimed geometry: an earlier symmetry owns a band of wall above every row of
// windows. A wall voxel at the band's edge sees only a sliver of free points, which fits a plane
// poorly; judged on those alone it counted as non-flat, the flat-step count restarted there,
// and the urshape crept along the band's edge into the wall between the windows. Flatness is
// the surface's: the labelled wall stays within a window's own flat margin.
TEST_F(ValidationFlatStepsTest, AWallStripBesideClaimedGeometryIsStillFlat) {
  const testing::FacadeElement& w0 = scene.elements[windows[0]];
  const double top = w0.hi.z();  // lintel top of the first floor's windows
  // The claimed band: wall from 0.05-0.25 m (a ragged edge, as claims quantised on another
  // symmetry's voxels leave) to 0.8 m above each floor's lintels.
  std::vector<std::int32_t> claimed(scene.cloud.size(), -1);
  for (std::size_t p = 0; p < scene.cloud.size(); ++p) {
    if (scene.label[p] >= 0) continue;
    const Eigen::Vector3f& q = scene.cloud.positions[p];
    const double above = std::fmod(q.z() - top + 3.0, 3.0);
    if (above > 0.15 + 0.1 * std::sin(17.0 * q.x()) && above < 0.8) claimed[p] = 0;
  }
  const Eigen::Vector3d reference(0.5 * (w0.lo.x() + w0.hi.x()) - 0.64, -0.03, top - 0.04);
  const double epsilon_res = 0.012;
  ValidationOptions o;
  o.noise = 0.002;
  o.fill_max_ratio = 0;  // growth alone
  auto v = ValidateSymmetry(scene.cloud, tree, claimed, reference, transforms, epsilon_res, o);
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  // How far (in x and z) each labelled wall point lies from the nearest window's box.
  double farthest = 0;
  std::size_t wall_labelled = 0, between = 0;
  for (std::size_t p = 0; p < scene.cloud.size(); ++p) {
    if (scene.label[p] >= 0 || v->point_instance[p] < 0) continue;
    ++wall_labelled;
    const Eigen::Vector3f& q = scene.cloud.positions[p];
    double nearest = 1e30, nearest_x = 1e30;
    for (int w : windows) {
      const auto& e = scene.elements[static_cast<std::size_t>(w)];
      const double dx = std::max({e.lo.x() - q.x(), 0.0, q.x() - e.hi.x()});
      nearest_x = std::min(nearest_x, dx);
      const double dz = std::max({e.lo.z() - q.z(), 0.0, q.z() - e.hi.z()});
      nearest = std::min(nearest, std::hypot(dx, dz));
    }
    farthest = std::max(farthest, nearest);
    between += nearest_x > 0.4 ? 1 : 0;
  }
  const double voxel = o.voxel_size_res * epsilon_res;
  std::printf("%zu urshape voxels (%zu filled); %zu wall points labelled, the farthest %.3f m (%.1f voxels) from a window, "
              "%zu more than 0.4 m beside every window\n", v->urshape_voxels, v->filled_voxels, wall_labelled, farthest,
              farthest / voxel, between);
  EXPECT_GT(v->urshape_voxels, 500u);
  // The gaps between windows are 1.14 m: beside every window by more than 0.4 m is where the
  // creep along the band's edge went (3,025 points before; a window's own flat margin, 3
  // diagonal voxel steps, reaches 0.31 m).
  EXPECT_LT(between, wall_labelled / 200);
}

// Flat gaps: at a coarse resolution (a 5-building city block at 1M points has eps_res = 3.2 cm)
// the wall between a window and the one above it is only a few voxels wide. Under the maps to
// the other windows of its floor, nothing stops the urshape's growth upwards: each instance's
// column is its own. When the non-flat geometry beyond a strip of flat voxels (the next window's
// sill) restarted the flat-step count, the urshape climbed the wall from window to window and
// became the whole column (city block: recall 0.67, precision 0.72). A non-flat voxel reached
// only across flat ones now continues the count (ValidationOptions::max_flat_bridge).
TEST_F(ValidationFlatStepsTest, TheUrshapeDoesNotClimbTheWallToTheWindowAbove) {
  const testing::FacadeElement& w0 = scene.elements[windows[0]];
  std::vector<RigidTransform> same_floor;
  for (std::size_t i = 1; i < windows.size(); ++i)
    if (std::abs(scene.elements[windows[i]].offset.z() - w0.offset.z()) < 0.01) same_floor.push_back(transforms[i - 1]);
  ASSERT_EQ(same_floor.size(), 2u);
  const Eigen::Vector3d reference(0.5 * (w0.lo.x() + w0.hi.x()) - 0.64, -0.03, w0.hi.z() - 0.04);
  auto above = [&](int bridge) {
    ValidationOptions o;
    o.noise = 0.002;
    o.max_flat_bridge = bridge;
    auto v = ValidateSymmetry(scene.cloud, tree, {}, reference, same_floor, 0.032, o);
    EXPECT_TRUE(v.ok()) << v.status().ToString();
    if (!v.ok()) return std::size_t{0};
    std::size_t own = 0, other = 0;
    for (std::uint32_t p : v->urshape_points) {
      own += scene.label[p] == windows[0];
      other += scene.label[p] >= 0 && scene.label[p] != windows[0];
    }
    std::printf("max_flat_bridge %d: %zu urshape voxels, %zu urshape points on its window, %zu on other windows\n", bridge,
                v->urshape_voxels, own, other);
    EXPECT_GT(own, 1000u);
    return other;
  };
  EXPECT_GT(above(3), 1000u);  // the old rule: the window above is reached
  EXPECT_EQ(above(0), 0u);
}

// The same grid at noise 0.5 eps_res (6 mm). A voxel just in front of or behind the wall sees
// only a small cap of it in its flatness sphere: judged by relative variation against the full
// sphere's extent, that cap's noise made it non-flat, each such voxel restarted the flat-step
// count, and the urshape crossed the wall into the next window (on the 3-station facade with the
// noise-free scan's lines: recall 0.81 / 0.64 on seeds 1 / 2; 0.93 / 0.90 after). The spread
// along the normal does not depend on the cap's size.
TEST(ValidationNoisyWallTest, OffSurfaceVoxelsOfANoisyWallAreFlat) {
  const testing::FacadeScene scene = WindowGridScene(0.006);
  const KdTree tree{scene.cloud.positions};
  std::vector<int> windows;
  std::vector<RigidTransform> transforms;
  PlainWindows(scene, windows, transforms);
  ASSERT_EQ(windows.size(), 9u);
  const testing::FacadeElement& w0 = scene.elements[windows[0]];
  const Eigen::Vector3d reference(0.5 * (w0.lo.x() + w0.hi.x()) - 0.64, -0.03, w0.hi.z() - 0.04);
  ValidationOptions o;
  o.noise = 0.006 * 0.8;  // the estimate sees the normal component of the range noise
  o.fill_max_ratio = 0;   // growth alone
  auto v = ValidateSymmetry(scene.cloud, tree, {}, reference, transforms, 0.012, o);
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  std::size_t wall_labelled = 0, between = 0;
  for (std::size_t p = 0; p < scene.cloud.size(); ++p) {
    if (scene.label[p] >= 0 || v->point_instance[p] < 0) continue;
    ++wall_labelled;
    const Eigen::Vector3f& q = scene.cloud.positions[p];
    double nearest_x = 1e30;
    for (int w : windows) {
      const auto& e = scene.elements[static_cast<std::size_t>(w)];
      nearest_x = std::min(nearest_x, std::max({e.lo.x() - q.x(), 0.0, q.x() - e.hi.x()}));
    }
    between += nearest_x > 0.4 ? 1 : 0;
  }
  std::printf("%zu urshape voxels, %zu instances; %zu wall points labelled, %zu more than 0.4 m beside every window\n",
              v->urshape_voxels, v->instances.size(), wall_labelled, between);
  EXPECT_GT(v->urshape_voxels, 500u);
  EXPECT_GE(v->instances.size(), 8u);
  EXPECT_LT(between, wall_labelled / 200);
}

// The generator's true window transforms on a 3-station facade: which parts of the windows does
// validation keep? Frames and reveals are where the plane fits mix surfaces, and where range and
// occlusion sample each surface differently per instance. Thesis settings against ours.
TEST(ValidationFacadeTest, TrueTransformsKeepFramesAndRevealsNotOnlyPanes) {
  const testing::FacadeScene scene = testing::GenerateFacadeScene({.points = 1'000'000, .stations = 3, .seed = 2});
  const KdTree tree(scene.cloud.positions);
  std::vector<int> windows;
  std::vector<char> is_window(scene.elements.size(), 0);
  for (std::size_t e = 0; e < scene.elements.size(); ++e)
    if (scene.elements[e].type == testing::FacadeElementType::kWindow) windows.push_back(static_cast<int>(e)), is_window[e] = 1;
  ASSERT_GE(windows.size(), 8u);
  std::vector<RigidTransform> transforms;
  for (std::size_t i = 1; i < windows.size(); ++i)
    transforms.push_back(RigidTransform::Translation(scene.elements[windows[i]].offset - scene.elements[windows[0]].offset));
  // Inside the top-left corner of the first window's frame (bounding box: sill to lintel top).
  const testing::FacadeElement& w0 = scene.elements[windows[0]];
  const Eigen::Vector3d reference(0.5 * (w0.lo.x() + w0.hi.x()) - 0.64, -0.03, w0.hi.z() - 0.04);
  const double epsilon_res = 0.0138;  // the pipeline's estimate on this scene
  enum Part { kFrame, kReveal, kPane, kWall, kParts };
  auto part_of = [&](std::size_t p) {
    const int e = scene.label[p];
    if (e < 0) return kWall;
    if (!is_window[e]) return kParts;
    const float y = scene.cloud.positions[p].y();  // wall plane y = 0, pane at y = 0.25
    return y < -0.003f ? kFrame : (y > 0.24f ? kPane : kReveal);
  };
  auto run = [&](const ValidationOptions& o, const char* name) {
    std::array<double, kParts> total{}, hit{};
    auto index = BuildValidationIndex(scene.cloud, tree, o, epsilon_res, 18);
    EXPECT_TRUE(index.ok()) << index.status().ToString();
    if (!index.ok()) return hit;
    auto v = ValidateSymmetry(**index, {}, reference, transforms, epsilon_res, o);
    EXPECT_TRUE(v.ok()) << v.status().ToString();
    if (!v.ok()) return hit;
    for (std::size_t p = 0; p < scene.cloud.size(); ++p) {
      const int part = part_of(p);
      if (part == kParts) continue;
      total[part] += 1;
      hit[part] += v->point_instance[p] >= 0 ? 1 : 0;
    }
    for (int i = 0; i < kParts; ++i) hit[i] /= std::max(1.0, total[i]);
    std::printf("%s: frame %.3f, reveal %.3f, pane %.3f of their points labelled; wall %.3f\n", name, hit[kFrame],
                hit[kReveal], hit[kPane], hit[kWall]);
    return hit;
  };
  ValidationOptions thesis;
  thesis.fit_spacing_res = 0;  // count-weighted fits (a random subset keeps the scan's densities)
  thesis.offset_spread = 0;
  const auto before = run(thesis, "thesis plane comparison");
  const auto after = run({}, "density-equalised fits, spread-aware offsets, reference by consensus");
  EXPECT_GT(after[kFrame], 0.7);
  EXPECT_GT(after[kReveal], 0.9);
  EXPECT_GT(after[kPane], 0.95);
  EXPECT_GT(after[kFrame], before[kFrame] + 0.15);
  EXPECT_LT(after[kWall], 0.4);  // the wall is background; a band around each window is expected
}

}  // namespace
}  // namespace symscan
