// FindSupportPlanes and FindSegmentCopies on a plate carrying four copies of a chiral L-shaped
// block (turned in the plate's plane, one mirrored) and two cylinders: the plate is the one
// support plane, the blocks are one group whose maps carry the representative onto each copy
// (the mirrored one a reflection), the cylinders another; bad inputs are refused by name.
#include "engine/symmetry/segment_copies.h"

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

constexpr double kSpacing = 0.01;

// The element: two boxes forming an L and a small cube on one arm, no bottom faces.
PointCloud Element() {
  const testing::SampleOptions o{.spacing = kSpacing};
  PointCloud e;
  auto add = [&](const PointCloud& part, const Eigen::Vector3f& at) {
    for (std::size_t i = 0; i < part.size(); ++i) {
      if (part.normals[i].z() < -0.5f && part.positions[i].z() < 1e-4f) continue;
      e.positions.push_back(part.positions[i] + at);
      e.normals.push_back(part.normals[i]);
    }
  };
  add(testing::SampleBox({0.30, 0.08, 0.06}, o), {0, 0, 0});
  add(testing::SampleBox({0.08, 0.22, 0.06}, o), {0, 0.08f, 0});
  add(testing::SampleBox({0.05, 0.05, 0.05}, o), {0.22f, 0.015f, 0.06f});
  return e;
}

RigidTransform Place(double angle_deg, const Eigen::Vector3d& at, bool mirrored) {
  Eigen::Matrix3d r = Eigen::AngleAxisd(angle_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (mirrored) r = r * Eigen::Vector3d(-1, 1, 1).asDiagonal();
  return *RigidTransform::FromLinearTranslation(r, at);
}

class SegmentCopiesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const PointCloud plate = testing::SamplePlane(2.0, 2.0, {.spacing = kSpacing});
    for (std::size_t i = 0; i < plate.size(); ++i) Add(plate.positions[i], plate.normals[i], -1);
    const PointCloud element = Element();
    places_ = {Place(0, {-0.6, -0.6, 0}, false), Place(70, {0.5, -0.5, 0}, false), Place(200, {0.6, 0.6, 0}, false),
               Place(35, {-0.5, 0.4, 0}, true)};
    for (std::size_t k = 0; k < places_.size(); ++k)
      for (std::size_t i = 0; i < element.size(); ++i)
        Add(places_[k].Apply(element.positions[i].cast<double>()).cast<float>(),
            places_[k].ApplyToVector(element.normals[i].cast<double>()).cast<float>(), static_cast<int>(k));
    const PointCloud cylinder = testing::SampleCylinder(0.06, 0.15, true, {.spacing = kSpacing});
    for (int k = 0; k < 2; ++k)
      for (std::size_t i = 0; i < cylinder.size(); ++i) {
        if (cylinder.normals[i].z() < -0.5f) continue;
        Add(cylinder.positions[i] + Eigen::Vector3f(-0.1f + 0.3f * k, 0.05f, 0.0f), cylinder.normals[i], 10 + k);
      }
  }
  void Add(const Eigen::Vector3f& p, const Eigen::Vector3f& n, int copy) {
    cloud_.positions.push_back(p);
    cloud_.normals.push_back(n);
    copy_.push_back(copy);
  }
  // The copy most of `points` belong to.
  int CopyOf(const std::vector<std::uint32_t>& points) const {
    std::map<int, int> count;
    for (std::uint32_t p : points) ++count[copy_[p]];
    return std::max_element(count.begin(), count.end(), [](const auto& a, const auto& b) { return a.second < b.second; })->first;
  }
  PointCloud cloud_;
  std::vector<int> copy_;  // -1 plate, 0-3 blocks, 10-11 cylinders
  std::vector<RigidTransform> places_;
};

TEST_F(SegmentCopiesTest, ThePlateIsTheSupportPlane) {
  const PointCells cells = BuildPointCells(cloud_.positions, 2 * kSpacing);
  ASSERT_EQ(cells.start.size(), cells.cells() + 1);
  auto support = FindSupportPlanes(cloud_, cells, kSpacing, 0, {});
  ASSERT_TRUE(support.ok()) << support.status().ToString();
  ASSERT_EQ(support->planes.size(), 1u);
  EXPECT_GT(std::abs(support->planes[0].normal.z()), 0.999);
  std::size_t plate = 0, plate_on = 0, element_on = 0;
  for (std::size_t p = 0; p < cloud_.size(); ++p) {
    plate += copy_[p] < 0;
    plate_on += copy_[p] < 0 && support->on_support[p];
    element_on += copy_[p] >= 0 && support->on_support[p];
  }
  EXPECT_GT(plate_on, 0.97 * static_cast<double>(plate));
  // Only the elements' lowest rows (within the plane tolerance of the plate) count as plate.
  EXPECT_LT(element_on, 0.06 * static_cast<double>(cloud_.size() - plate));
}

TEST_F(SegmentCopiesTest, TheBlocksAndTheCylindersAreTwoGroupsWithTheirMaps) {
  auto found = FindSegmentCopies(cloud_, {}, {}, kSpacing, 0, {});
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  EXPECT_EQ(found->stats.support_planes, 1u);
  EXPECT_EQ(found->stats.segments, 6u);
  ASSERT_EQ(found->groups.size(), 2u);
  const SegmentCopyGroup& blocks = found->groups[0];
  const int rep = CopyOf(blocks.urshape_points);
  ASSERT_GE(rep, 0);
  ASSERT_LT(rep, 4);
  ASSERT_EQ(blocks.copies.size(), 3u);
  const PointCloud element = Element();
  for (const SegmentCopy& c : blocks.copies) {
    const int k = CopyOf(c.points);
    ASSERT_GE(k, 0);
    ASSERT_LT(k, 4);
    EXPECT_NE(k, rep);
    // The map carries every point of the representative to where the copy's point is.
    const RigidTransform truth = places_[static_cast<std::size_t>(k)] * places_[static_cast<std::size_t>(rep)].Inverse();
    EXPECT_EQ(c.transform.is_reflection(), truth.is_reflection()) << "copy " << k;
    double worst = 0;
    for (const auto& x : element.positions) {
      const Eigen::Vector3d at_rep = places_[static_cast<std::size_t>(rep)].Apply(x.cast<double>());
      worst = std::max(worst, (c.transform.Apply(at_rep) - truth.Apply(at_rep)).norm());
    }
    EXPECT_LT(worst, 0.5 * kSpacing) << "copy " << k;
    EXPECT_GT(std::min(c.cover_forward, c.cover_backward), 0.8) << "copy " << k;
  }
  const SegmentCopyGroup& cylinders = found->groups[1];
  ASSERT_EQ(cylinders.copies.size(), 1u);
  EXPECT_GE(CopyOf(cylinders.urshape_points), 10);
  EXPECT_GE(CopyOf(cylinders.copies[0].points), 10);
  ASSERT_EQ(found->on_support.size(), cloud_.size());
}

TEST_F(SegmentCopiesTest, ClaimedPointsAreLeftOut) {
  std::vector<std::int32_t> claimed(cloud_.size(), -1);
  for (std::size_t p = 0; p < cloud_.size(); ++p)
    if (copy_[p] >= 10) claimed[p] = 0;
  auto found = FindSegmentCopies(cloud_, claimed, {}, kSpacing, 0, {});
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  ASSERT_EQ(found->groups.size(), 1u);
  EXPECT_EQ(found->groups[0].copies.size(), 3u);
}

TEST_F(SegmentCopiesTest, AMeshPieceHoldingPlateAndBlocksIsAnAssembly) {
  // The plate and the blocks as one mesh piece, each cylinder a piece of its own: the blocks
  // still come apart from the plate, and the groups are the same.
  std::vector<std::int32_t> parts(cloud_.size());
  for (std::size_t p = 0; p < cloud_.size(); ++p) parts[p] = copy_[p] >= 10 ? copy_[p] - 9 : 0;
  auto found = FindSegmentCopies(cloud_, {}, parts, kSpacing, 0, {});
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  ASSERT_EQ(found->groups.size(), 2u);
  EXPECT_EQ(found->groups[0].copies.size(), 3u);
  EXPECT_EQ(found->groups[1].copies.size(), 1u);
  EXPECT_EQ(FindSegmentCopies(cloud_, {}, std::vector<std::int32_t>(3, 0), kSpacing, 0, {}).status().code(),
            StatusCode::kInvalidArgument);
}

// Four wheels (capped cylinders on their side) touching a long body, as a mesh of five pieces
// samples: the scan segments join everything into one, the pieces keep the wheels apart. As a
// scan (no pieces) the one segment is cut where the wheels meet the body, and the wheels pair
// as parts; compared only whole, nothing pairs.
TEST(SegmentCopiesMeshTest, PiecesThatTouchAreComparedOnTheirOwn) {
  const testing::SampleOptions o{.spacing = kSpacing};
  PointCloud cloud;
  std::vector<std::int32_t> parts;
  const PointCloud body = testing::SampleBox({1.0, 0.2, 0.2}, o);
  for (std::size_t i = 0; i < body.size(); ++i) {
    cloud.positions.push_back(body.positions[i] + Eigen::Vector3f(0, 0, 0.12f));
    cloud.normals.push_back(body.normals[i]);
    parts.push_back(0);
  }
  const PointCloud wheel = testing::SampleCylinder(0.12, 0.06, true, o);
  const Eigen::Matrix3f side = Eigen::AngleAxisf(static_cast<float>(M_PI / 2), Eigen::Vector3f::UnitX()).toRotationMatrix();
  const float xs[] = {0.15f, 0.85f};
  for (int k = 0; k < 4; ++k) {
    // Axis along y, the inner cap on the body's side face.
    const Eigen::Vector3f at(xs[k % 2], k < 2 ? 0.0f : 0.26f, 0.22f);
    for (std::size_t i = 0; i < wheel.size(); ++i) {
      cloud.positions.push_back(side * wheel.positions[i] + at);
      cloud.normals.push_back(side * wheel.normals[i]);
      parts.push_back(1 + k);
    }
  }
  SegmentCopiesOptions whole_only;
  whole_only.split_concave = false;
  auto merged = FindSegmentCopies(cloud, {}, {}, kSpacing, 0, whole_only);
  ASSERT_TRUE(merged.ok()) << merged.status().ToString();
  EXPECT_EQ(merged->stats.segments, 1u);
  EXPECT_TRUE(merged->groups.empty());
  auto cut = FindSegmentCopies(cloud, {}, {}, kSpacing, 0, {});
  ASSERT_TRUE(cut.ok()) << cut.status().ToString();
  EXPECT_EQ(cut->stats.split_segments, 1u);
  auto wheel_share = [&](const std::vector<std::uint32_t>& points) {
    std::size_t on_wheel = 0;
    for (std::uint32_t p : points) on_wheel += parts[p] >= 1;
    return static_cast<double>(on_wheel) / static_cast<double>(points.size());
  };
  // The wheels' group: each part a wheel with some of the body side it stands on (its inner
  // cap lies on the side face, a sheet seen from both sides, which is never cut).
  const SegmentCopyGroup* wheels = nullptr;
  for (const auto& g : cut->groups)
    if (wheel_share(g.urshape_points) > 0.5) wheels = &g;
  ASSERT_NE(wheels, nullptr);
  ASSERT_EQ(wheels->copies.size(), 3u);
  std::size_t wheel_points = 0, grouped = 0;
  for (std::int32_t k : parts) wheel_points += k >= 1;
  for (std::uint32_t p : wheels->urshape_points) grouped += parts[p] >= 1;
  for (const SegmentCopy& c : wheels->copies) {
    EXPECT_GT(wheel_share(c.points), 0.6);
    for (std::uint32_t p : c.points) grouped += parts[p] >= 1;
  }
  EXPECT_GT(static_cast<double>(grouped), 0.9 * static_cast<double>(wheel_points));
  auto found = FindSegmentCopies(cloud, {}, parts, kSpacing, 0, {});
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  EXPECT_EQ(found->stats.segments, 5u);
  ASSERT_EQ(found->groups.size(), 1u);
  ASSERT_EQ(found->groups[0].copies.size(), 3u);
  auto piece = [&](const std::vector<std::uint32_t>& points) {
    for (std::uint32_t p : points)
      if (parts[p] != parts[points.front()]) return -1;
    return parts[points.front()];
  };
  EXPECT_GE(piece(found->groups[0].urshape_points), 1);
  for (const SegmentCopy& c : found->groups[0].copies) {
    EXPECT_GE(piece(c.points), 1);
    EXPECT_GT(std::min(c.cover_forward, c.cover_backward), 0.9);
  }
}

// Two overlapping spheres (a ball model's atoms) are one segment that matches nothing whole;
// cut at the circle where they meet, the two parts pair, and the map carries one sphere's points
// onto the other sphere. Without the cut nothing pairs.
TEST(SegmentCopiesConcaveTest, TouchingCopiesPairAsParts) {
  const double spacing = 0.02, radius = 0.5;
  const PointCloud sphere = testing::SampleSphere(radius, {.spacing = spacing});
  const Eigen::Vector3f centre[2] = {{0, 0, 0}, {0.75f, 0.1f, 0}};
  PointCloud cloud;
  std::vector<int> on;
  for (int k = 0; k < 2; ++k)
    for (std::size_t i = 0; i < sphere.size(); ++i) {
      const Eigen::Vector3f p = sphere.positions[i] + centre[k];
      if ((p - centre[1 - k]).norm() <= radius) continue;
      cloud.positions.push_back(p);
      cloud.normals.push_back(sphere.normals[i]);
      on.push_back(k);
    }
  SegmentCopiesOptions whole_only;
  whole_only.split_concave = false;
  auto none = FindSegmentCopies(cloud, {}, {}, spacing, 0, whole_only);
  ASSERT_TRUE(none.ok()) << none.status().ToString();
  EXPECT_EQ(none->stats.segments, 1u);
  EXPECT_TRUE(none->groups.empty());
  auto found = FindSegmentCopies(cloud, {}, {}, spacing, 0, {});
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  EXPECT_EQ(found->stats.split_segments, 1u);
  EXPECT_EQ(found->stats.concave_parts, 2u);
  ASSERT_EQ(found->groups.size(), 1u);
  const SegmentCopyGroup& g = found->groups[0];
  ASSERT_EQ(g.copies.size(), 1u);
  auto sphere_of = [&](const std::vector<std::uint32_t>& pts) {
    std::size_t first = 0;
    for (std::uint32_t p : pts) first += on[p] == 0;
    EXPECT_TRUE(first == 0 || first == pts.size()) << first << " of " << pts.size();
    return first > 0 ? 0 : 1;
  };
  const int rep = sphere_of(g.urshape_points), copy = sphere_of(g.copies[0].points);
  EXPECT_NE(rep, copy);
  for (std::size_t i = 0; i < g.urshape_points.size(); i += 7) {
    const Eigen::Vector3d mapped = g.copies[0].transform.Apply(cloud.positions[g.urshape_points[i]].cast<double>());
    EXPECT_NEAR((mapped - centre[copy].cast<double>()).norm(), radius, 2 * spacing);
  }
}

TEST_F(SegmentCopiesTest, BadInputsAreRefusedByName) {
  SegmentCopiesOptions bad;
  bad.min_cover = 0;
  auto r = FindSegmentCopies(cloud_, {}, {}, kSpacing, 0, bad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("min_cover"), std::string::npos);
  bad = {};
  bad.support.min_area_fraction = 2;
  r = FindSegmentCopies(cloud_, {}, {}, kSpacing, 0, bad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("min_area_fraction"), std::string::npos);
  EXPECT_EQ(FindSegmentCopies(cloud_, {}, {}, 0, 0, {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(FindSegmentCopies(cloud_, std::vector<std::int32_t>(3, -1), {}, kSpacing, 0, {}).status().code(),
            StatusCode::kInvalidArgument);
  PointCloud bare;
  bare.positions = cloud_.positions;
  EXPECT_EQ(FindSegmentCopies(bare, {}, {}, kSpacing, 0, {}).status().code(), StatusCode::kFailedPrecondition);
  PointCloud empty;
  empty.normals.clear();
  auto none = FindSegmentCopies(empty, {}, {}, kSpacing, 0, {});
  // An empty cloud has no normals either: refused the same way, not a crash.
  EXPECT_FALSE(none.ok());
}

}  // namespace
}  // namespace symscan
