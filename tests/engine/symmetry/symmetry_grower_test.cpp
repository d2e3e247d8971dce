// SymmetryGrower, the region growing of geometric validation (thesis 4.4.1-4.4.3): seed screening,
// claimed points, the free-point trees, flatness and flat steps, on the glyph plate and a window
// grid with the generators' true transforms.
#include "engine/symmetry/symmetry_grower.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "tests/support/validation_scenes.h"

namespace symscan {
namespace {

using SymmetryGrowerTest = testing::GlyphCopiesTest;
using SymmetryGrowerFlatStepsTest = testing::WindowGridTest;

// A line-matching candidate that also maps the glyph onto every copy of the other glyph type,
// which an earlier symmetry already owns (a city block: a window matched with windows already
// claimed). Those instances are holes at every seed voxel, more than 30 % of all, so without
// screening the urshape stays empty; seed screening drops exactly them.
TEST_F(SymmetryGrowerTest, SeedScreeningDropsInstancesOnClaimedGeometry) {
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

TEST_F(SymmetryGrowerTest, ClaimedPointsAreNeverReassigned) {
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
TEST_F(SymmetryGrowerTest, FreePointTreesGiveTheSameValidation) {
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

// Flat steps beside claimed geometry: an earlier symmetry owns a band of wall above every row of
// windows. A wall voxel at the band's edge sees only a sliver of free points, which fits a plane
// poorly; judged on those alone it counted as non-flat, the flat-step count restarted there,
// and the urshape crept along the band's edge into the wall between the windows. Flatness is
// the surface's: the labelled wall stays within a window's own flat margin.
TEST_F(SymmetryGrowerFlatStepsTest, AWallStripBesideClaimedGeometryIsStillFlat) {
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
TEST_F(SymmetryGrowerFlatStepsTest, TheUrshapeDoesNotClimbTheWallToTheWindowAbove) {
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
TEST(SymmetryGrowerNoisyWallTest, OffSurfaceVoxelsOfANoisyWallAreFlat) {
  const testing::FacadeScene scene = testing::WindowGridScene(0.006);
  const KdTree tree{scene.cloud.positions};
  std::vector<int> windows;
  std::vector<RigidTransform> transforms;
  testing::PlainWindows(scene, windows, transforms);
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

// The grower's own calls in order: screening keeps the true transforms, growth yields every
// copy, and a stopped Progress stops growth with CANCELLED.
TEST_F(SymmetryGrowerTest, TrueTransformsPassScreeningAndGrowIntoEveryCopy) {
  auto index = BuildValidationIndex(plate_.cloud, *tree_, {}, 0.009, 3);
  ASSERT_TRUE(index.ok()) << index.status().ToString();
  const std::vector<std::int32_t> claimed;
  SymmetryGrower grower(**index, claimed, Reference(), TrueTransforms(), 0.009, {}, NullProgress());
  EXPECT_FALSE(grower.ScreenSeed().has_value());  // no instance to drop
  ASSERT_TRUE(grower.Grow().ok());
  const ValidatedSymmetry v = grower.Finish();
  ASSERT_EQ(v.instances.size(), copies_.size());
  EXPECT_GT(v.urshape_voxels, 100u);
  EXPECT_GT(v.feature_voxels, 8u);
  std::size_t labelled = 0;
  for (std::size_t i = 0; i < v.instances.size(); ++i) labelled += v.instance_points[i];
  EXPECT_EQ(labelled, v.point_instance.labelled());
}

TEST_F(SymmetryGrowerTest, AStoppedProgressCancelsGrowth) {
  auto index = BuildValidationIndex(plate_.cloud, *tree_, {}, 0.009, 3);
  ASSERT_TRUE(index.ok());
  const std::vector<std::int32_t> claimed;
  Progress stopped;
  stopped.RequestStop();
  SymmetryGrower grower(**index, claimed, Reference(), TrueTransforms(), 0.009, {}, stopped);
  EXPECT_EQ(grower.Grow().code(), StatusCode::kCancelled);
}

}  // namespace
}  // namespace symscan
