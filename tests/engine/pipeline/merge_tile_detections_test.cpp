#include "engine/pipeline/merge_tile_detections.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace symscan {
namespace {

constexpr double kSpacing = 0.05;

// An L bracket with a post: a 1 x 1 floor, a 1 x 1 wall at x = 0 and a 0.4 high post.
std::vector<Eigen::Vector3f> Bracket() {
  std::vector<Eigen::Vector3f> p;
  for (double a = 0; a <= 1.0001; a += kSpacing)
    for (double b = 0; b <= 1.0001; b += kSpacing) {
      p.emplace_back(a, b, 0);
      if (a > 0) p.emplace_back(0, b, a);
    }
  for (double z = kSpacing; z <= 0.4; z += kSpacing) p.emplace_back(0.7, 0.7, z);
  return p;
}

// A dome of radius 0.5 (a different element type of a similar size).
std::vector<Eigen::Vector3f> Dome() {
  std::vector<Eigen::Vector3f> p;
  for (double t = 0; t < M_PI / 2; t += 0.06)
    for (double f = 0; f < 2 * M_PI; f += 0.06 / std::max(0.2, std::sin(t)))
      p.emplace_back(0.5 + 0.5 * std::sin(t) * std::cos(f), 0.5 + 0.5 * std::sin(t) * std::sin(f), 0.5 * std::cos(t));
  return p;
}

struct Scene {
  PointCloud whole;
  std::vector<int> element;  // per point
  std::vector<double> element_x;
};

// The shape at x, turned by `turn` quarter turns about z (about its footprint's centre).
void Add(Scene& s, const std::vector<Eigen::Vector3f>& shape, double x, int turn = 0) {
  const int e = static_cast<int>(s.element_x.size());
  s.element_x.push_back(x);
  const Eigen::Matrix3f r = Eigen::AngleAxisf(static_cast<float>(turn * M_PI / 2), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  const Eigen::Vector3f pivot(0.5f, 0.5f, 0.f);
  for (const auto& p : shape) {
    s.whole.positions.push_back(r * (p - pivot) + pivot + Eigen::Vector3f(static_cast<float>(x), 0, 0));
    s.element.push_back(e);
  }
}

Tile MakeTile(int index, double core_lo, double core_hi, double pad, bool last) {
  Tile t;
  t.index = index;
  t.cell = {index, 0, 0};
  t.core_min = {core_lo, -1, -1};
  t.core_max = {core_hi, 2, 2};
  t.min = {core_lo - pad, -1, -1};
  t.max = {core_hi + pad, 2, 2};
  t.last_x = last;
  t.last_y = t.last_z = true;
  return t;
}

// The tile's detection: one symmetry per element type seen whole in the padded box, its
// urshape the first such element, instances translations onto the others.
TileDetection Detect(const Scene& s, const Tile& t, const std::vector<std::vector<int>>& types) {
  TileDetection d;
  d.tile = t;
  for (std::size_t i = 0; i < s.whole.size(); ++i)
    if (t.Contains(s.whole.positions[i])) d.points.push_back(static_cast<std::uint32_t>(i));
  d.point_symmetry.assign(d.points.size(), -1);
  d.point_instance.assign(d.points.size(), -1);
  for (const std::vector<int>& elements : types) {
    TileSymmetry sym;
    const int s_id = static_cast<int>(d.symmetries.size());
    const double x0 = s.element_x[elements[0]];
    for (std::size_t k = 0; k < elements.size(); ++k) {
      sym.instances.push_back(RigidTransform::Translation({s.element_x[elements[k]] - x0, 0, 0}));
      for (std::size_t j = 0; j < d.points.size(); ++j)
        if (s.element[d.points[j]] == elements[k]) {
          d.point_symmetry[j] = s_id;
          d.point_instance[j] = static_cast<int>(k);
          if (k == 0) sym.urshape.positions.push_back(s.whole.positions[d.points[j]]);
        }
    }
    d.symmetries.push_back(std::move(sym));
  }
  return d;
}

// Brackets at x = 0, 3, 6, 9 and, turned a quarter about z, at 20, 23; domes at 14 and 17.
// Tile cores [0, 6), [6, 12), [12, 24], padded by 1.5: the bracket at 6 lies in the overlap of
// tiles 0 and 1; tile 2's brackets share no instance with the others (joined by shape, a
// rotation: a wrong order of composing the maps moves them).
struct Fixture {
  Scene scene;
  std::vector<TileDetection> tiles;
  Fixture() {
    for (double x : {0.0, 3.0, 6.0, 9.0}) Add(scene, Bracket(), x);
    for (double x : {20.0, 23.0}) Add(scene, Bracket(), x, 1);
    Add(scene, Dome(), 14);
    Add(scene, Dome(), 17);
    tiles.push_back(Detect(scene, MakeTile(0, 0, 6, 1.5, false), {{0, 1, 2}}));
    tiles.push_back(Detect(scene, MakeTile(1, 6, 12, 1.5, false), {{2, 3}}));
    tiles.push_back(Detect(scene, MakeTile(2, 12, 24, 1.5, true), {{4, 5}, {6, 7}}));
  }
};

TEST(MergeTileDetectionsTest, OneSymmetryPerElementTypeWithEveryPlacementOnce) {
  Fixture f;
  auto r = MergeTileDetections(f.scene.whole, f.tiles, kSpacing, 5 * kSpacing);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const SymmetryDetection& d = r->detection;
  ASSERT_EQ(d.symmetries.size(), 2u);  // brackets, domes
  EXPECT_EQ(r->stats.tile_symmetries, 4u);
  EXPECT_EQ(r->stats.tile_instances, 9u);
  EXPECT_EQ(r->stats.duplicates, 1u);  // the bracket at x = 6, found by tiles 0 and 1
  const DetectedSymmetry& brackets = d.symmetries[0];
  ASSERT_EQ(brackets.instances.size(), 6u);
  // Instance 0 is the identity; each placement carries the urshape's centre onto one
  // bracket's centre, each bracket once; two of them turn a quarter about z.
  EXPECT_EQ(brackets.instances[0].translation().norm(), 0.0);
  std::vector<Eigen::Vector3d> centres(6, Eigen::Vector3d::Zero());
  std::vector<int> counts(6, 0);
  for (std::size_t i = 0; i < f.scene.whole.size(); ++i)
    if (f.scene.element[i] < 6) centres[f.scene.element[i]] += f.scene.whole.positions[i].cast<double>(), ++counts[f.scene.element[i]];
  for (int e = 0; e < 6; ++e) centres[e] /= counts[e];
  std::set<int> hit;
  int turned = 0;
  for (const auto& t : brackets.instances) {
    const Eigen::Vector3d c = t.Apply(brackets.reference);
    int nearest = 0;
    for (int e = 1; e < 6; ++e)
      if ((centres[e] - c).norm() < (centres[nearest] - c).norm()) nearest = e;
    EXPECT_LT((centres[nearest] - c).norm(), 0.05) << "a placement lands between brackets";
    hit.insert(nearest);
    const double angle = t.RotationAngleTo(RigidTransform());
    EXPECT_TRUE(angle < 0.02 || std::abs(angle - M_PI / 2) < 0.02) << angle;
    turned += angle > 0.5 ? 1 : 0;
  }
  EXPECT_EQ(hit.size(), 6u);  // no placement counted twice
  EXPECT_TRUE(turned == 2 || turned == 4) << turned;
  EXPECT_EQ(d.symmetries[1].instances.size(), 2u);
  // Every element point is labelled, each element with one instance of its type.
  std::map<int, std::set<std::pair<int, int>>> labels_of;
  for (std::size_t i = 0; i < f.scene.whole.size(); ++i) {
    ASSERT_GE(d.point_symmetry[i], 0) << "point " << i << " of element " << f.scene.element[i];
    labels_of[f.scene.element[i]].insert({d.point_symmetry[i], d.point_instance[i]});
  }
  std::set<std::pair<int, int>> used;
  for (const auto& [e, l] : labels_of) {
    EXPECT_EQ(l.size(), 1u) << "element " << e;
    EXPECT_TRUE(used.insert(*l.begin()).second) << "element " << e << " shares its instance";
  }
  // The urshape is the scan's points at the first placement.
  EXPECT_GE(brackets.urshape_points.size(), Bracket().size() * 9 / 10);
}

TEST(MergeTileDetectionsTest, DifferentElementTypesStayApartAndBadLabelsAreRefused) {
  Fixture f;
  // Without the domes' tile symmetry: the domes stay unlabelled; nothing joins them to brackets.
  f.tiles[2].symmetries.pop_back();
  for (auto& s : f.tiles[2].point_symmetry)
    if (s == 1) s = -1;
  for (std::size_t j = 0; j < f.tiles[2].point_symmetry.size(); ++j)
    if (f.tiles[2].point_symmetry[j] < 0) f.tiles[2].point_instance[j] = -1;
  auto r = MergeTileDetections(f.scene.whole, f.tiles, kSpacing, 5 * kSpacing);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->detection.symmetries.size(), 1u);
  for (std::size_t i = 0; i < f.scene.whole.size(); ++i)
    if (f.scene.element[i] >= 6) EXPECT_EQ(r->detection.point_symmetry[i], -1);

  Fixture bad;
  bad.tiles[1].point_instance[0] = 5;
  bad.tiles[1].point_symmetry[0] = 0;
  EXPECT_EQ(MergeTileDetections(bad.scene.whole, bad.tiles, kSpacing, 5 * kSpacing).status().code(), StatusCode::kInvalidArgument);
  Fixture short_labels;
  short_labels.tiles[0].point_symmetry.pop_back();
  EXPECT_EQ(MergeTileDetections(short_labels.scene.whole, short_labels.tiles, kSpacing, 5 * kSpacing).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(MergeTileDetections(f.scene.whole, f.tiles, 0, 1).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(MergeTileDetections(f.scene.whole, f.tiles, kSpacing, 5 * kSpacing, {.min_join_coverage = 2}).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
