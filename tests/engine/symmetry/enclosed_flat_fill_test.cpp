// SymmetryGrower::FillEnclosedRegions (enclosed_flat_fill.cpp): flat regions the urshape encloses
// (a window pane inside its frame) join it, the open wall around the windows does not.
#include "engine/symmetry/symmetry_grower.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "tests/support/validation_scenes.h"

namespace symscan {
namespace {

using EnclosedFlatFillTest = testing::WindowGridTest;

// Enclosed flat regions: a window pane lies further from the frame than max_flat_steps allows,
// so growing alone leaves it out; the fill adds it because the window's own urshape voxels
// (reveal creases, frame) bound it, while the wall around the windows, connected to every
// other window, stays out.
TEST_F(EnclosedFlatFillTest, WindowPanesAreFilledTheWallIsNot) {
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

// The fill directly on the grower: after growth (whose urshape leaves the pane out), the fill
// adds voxels; it does nothing when off, and stops with CANCELLED once the Progress is stopped.
class EnclosedFlatFillGrowerTest : public testing::WindowGridTest {
 protected:
  ValidatedSymmetry GrowAndFill(double fill_max_ratio, Status* fill_status = nullptr, bool stop = false) {
    ValidationOptions o;
    o.fill_max_ratio = fill_max_ratio;
    o.noise = 0.002;
    auto index = BuildValidationIndex(scene.cloud, tree, o, 0.012, 3);
    EXPECT_TRUE(index.ok());
    const testing::FacadeElement& w0 = scene.elements[windows[0]];
    const Eigen::Vector3d reference(0.5 * (w0.lo.x() + w0.hi.x()) - 0.64, -0.03, 0.9 + 1.6 + 0.04);
    const std::vector<std::int32_t> claimed;
    Progress progress;
    SymmetryGrower grower(**index, claimed, reference, transforms, 0.012, o, progress);
    EXPECT_TRUE(grower.Grow().ok());
    if (stop) progress.RequestStop();
    const Status s = grower.FillEnclosedRegions();
    if (fill_status) *fill_status = s;
    return grower.Finish();
  }
};

TEST_F(EnclosedFlatFillGrowerTest, FillingAddsTheEnclosedVoxelsOnlyWhenOn) {
  const ValidatedSymmetry off = GrowAndFill(0);
  const ValidatedSymmetry on = GrowAndFill(2.0);
  EXPECT_EQ(off.filled_voxels, 0u);
  EXPECT_GT(on.filled_voxels, 0u);
  EXPECT_EQ(on.urshape_voxels, off.urshape_voxels + on.filled_voxels);
  EXPECT_GT(CoveredPoints(on), CoveredPoints(off));
}

TEST_F(EnclosedFlatFillGrowerTest, AStoppedProgressCancelsTheFill) {
  Status s;
  const ValidatedSymmetry v = GrowAndFill(2.0, &s, /*stop=*/true);
  EXPECT_EQ(s.code(), StatusCode::kCancelled);
  EXPECT_EQ(v.filled_voxels, 0u);
}

}  // namespace
}  // namespace symscan
