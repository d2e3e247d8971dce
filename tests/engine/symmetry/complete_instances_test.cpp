// CompleteInstances on a plate with raised blocks at x = 0, 1, 2, 3 and none at x = 4: a
// symmetry that knows the blocks at 0 and 1 gets 2 and 3 from the unit step, and nothing where
// the plate is flat.
#include "engine/symmetry/complete_instances.h"

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

class CompleteInstancesTest : public ::testing::Test {
 protected:
  void SetUp() override { Build(false); }
  // hide_sides: block 3's -x and -y faces are not sampled (a scanner at +x, +y sees only the
  // others), so its edges there show one face.
  void Build(bool hide_sides) {
    cloud_ = {};
    block_.clear();
    const testing::SampleOptions o{.spacing = 0.01};
    PointCloud plate = testing::SamplePlane(5.5, 1.0, o);  // z = 0, normals +z (centred)
    for (auto& p : plate.positions) p += Eigen::Vector3f(2.25f, 0.f, 0.f);
    Append(plate, -1);
    for (int b = 0; b < 4; ++b) {
      PointCloud box = testing::SampleBox({0.3, 0.3, 0.1}, o);
      for (std::size_t i = 0; i < box.size(); ++i) {
        if (box.normals[i].z() < -0.5f) continue;  // the bottom face lies on the plate
        // Hidden faces are dropped by Append, like the bottom face (marked by a downward normal).
        if (hide_sides && b == 3 && (box.normals[i].x() < -0.5f || box.normals[i].y() < -0.5f)) box.normals[i].z() = -1.f;
        box.positions[i] += Eigen::Vector3f(static_cast<float>(b) - 0.15f, -0.15f, 0.f);
      }
      Append(box, b);
    }
    tree_ = std::make_unique<KdTree>(cloud_.positions);
    features_ = std::make_unique<LineFeatures>(LineFeatures{lines_, graph_, bases_, 0.01, 0.05, 5.6});
    matcher_ = std::make_unique<LineMatcher>(*features_, inner_);
  }
  void Append(const PointCloud& c, int block) {
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (block >= 0 && c.normals[i].z() < -0.5f) continue;
      cloud_.positions.push_back(c.positions[i]);
      cloud_.normals.push_back(c.normals[i]);
      block_.push_back(block);
    }
  }
  // Labels block 0 and 1 (and the plate within 0.1 of them) as instances 0 and 1 of symmetry 0.
  void Known(std::vector<std::uint32_t>& urshape, std::vector<std::int32_t>& sym, std::vector<std::int32_t>& inst) {
    sym.assign(cloud_.size(), -1);
    inst.assign(cloud_.size(), -1);
    for (std::uint32_t i = 0; i < cloud_.size(); ++i) {
      const Eigen::Vector3f& p = cloud_.positions[i];
      for (int b = 0; b < 2; ++b) {
        if (std::fabs(p.x() - b) > 0.25f || std::fabs(p.y()) > 0.25f) continue;
        sym[i] = 0;
        inst[i] = b;
        if (b == 0) urshape.push_back(i);
      }
    }
  }

  // Block 2 already belongs to another symmetry (label 1).
  void ClaimBlockTwo(std::vector<std::int32_t>& sym) const {
    for (std::size_t i = 0; i < cloud_.size(); ++i)
      if (std::fabs(cloud_.positions[i].x() - 2.f) < 0.3f) sym[i] = 1;
  }

  PointCloud cloud_;
  std::vector<int> block_;
  std::unique_ptr<KdTree> tree_;
  std::vector<LineSample> lines_;
  FeatureGraph graph_;
  std::vector<Base> bases_;
  InnerLoopOptions inner_;
  std::unique_ptr<LineFeatures> features_;
  std::unique_ptr<LineMatcher> matcher_;
};

// The instances a completion added, appended to the symmetry's as DetectSymmetries does.
void AppendAdded(const CompletionResult& r, std::vector<RigidTransform>& instances, std::vector<std::size_t>& points) {
  ASSERT_EQ(r.instances.size(), r.instance_points.size());
  instances.insert(instances.end(), r.instances.begin(), r.instances.end());
  points.insert(points.end(), r.instance_points.begin(), r.instance_points.end());
}

TEST_F(CompleteInstancesTest, TheUnitStepAddsTheBlocksAndNotTheFlatPlate) {
  std::vector<std::uint32_t> urshape;
  std::vector<std::int32_t> sym, inst;
  Known(urshape, sym, inst);
  std::vector<RigidTransform> instances = {RigidTransform(), RigidTransform::Translation({1, 0, 0})};
  std::vector<std::size_t> points = {urshape.size(), urshape.size()};
  const std::vector<RigidTransform> maps = {RigidTransform::Translation({1, 0, 0})};
  auto added = CompleteInstances(cloud_, *tree_, *matcher_, maps, 0.05, 25, 0.1, {},
                                 {.id = 0, .base0 = UINT32_MAX, .reference = {0, 0, 0.05}, .urshape_points = &urshape,
                                  .instances = &instances, .instance_points = &points},
                                 sym, inst);
  ASSERT_TRUE(added.ok()) << added.status().ToString();
  AppendAdded(*added, instances, points);
  EXPECT_EQ(added->instances.size(), 2u);
  ASSERT_EQ(instances.size(), 4u);
  // The scan alignment refines the exact step only at float precision.
  EXPECT_NEAR(instances[2].translation().x(), 2.0, 1e-4);
  EXPECT_NEAR(instances[3].translation().x(), 3.0, 1e-4);
  // Blocks 2 and 3 are labelled as instances 2 and 3; nothing near x = 4.
  std::size_t on_block[4] = {0, 0, 0, 0}, near_four = 0;
  for (std::size_t i = 0; i < cloud_.size(); ++i) {
    if (block_[i] >= 2 && sym[i] == 0) on_block[block_[i]] += inst[i] == block_[i] ? 1 : 0;
    if (std::fabs(cloud_.positions[i].x() - 4.f) < 0.4f && sym[i] >= 0) ++near_four;
  }
  for (int b = 2; b < 4; ++b) {
    std::size_t total = 0;
    for (std::size_t i = 0; i < cloud_.size(); ++i) total += block_[i] == b ? 1 : 0;
    EXPECT_GT(static_cast<double>(on_block[b]) / static_cast<double>(total), 0.95) << "block " << b;
  }
  EXPECT_EQ(near_four, 0u);  // the reference lands 5 cm above the plate there: the support decides
  EXPECT_EQ(points.size(), 4u);
}

// A composed map is a few cm off: point-to-plane alignment of the urshape's voxels on the scan
// brings the added blocks back to their place (without it they stay 2 cm and 1 degree off).
TEST_F(CompleteInstancesTest, ScanAlignmentCorrectsAnOffMap) {
  const RigidTransform off = RigidTransform::Translation({1.02, 0.01, 0}) *
                             RigidTransform::Orthonormalized(Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                                                             Eigen::Vector3d::Zero());
  for (int iterations : {8, 0}) {
    std::vector<std::uint32_t> urshape;
    std::vector<std::int32_t> sym, inst;
    Known(urshape, sym, inst);
    std::vector<RigidTransform> instances = {RigidTransform(), RigidTransform::Translation({1, 0, 0})};
    std::vector<std::size_t> points = {urshape.size(), urshape.size()};
    auto added = CompleteInstances(cloud_, *tree_, *matcher_, {off}, 0.05, 25, 0.1, {.scan_alignment_iterations = iterations},
                                   {.id = 0, .base0 = UINT32_MAX, .reference = {0, 0, 0.05}, .urshape_points = &urshape,
                                    .instances = &instances, .instance_points = &points},
                                   sym, inst);
    ASSERT_TRUE(added.ok()) << added.status().ToString();
    AppendAdded(*added, instances, points);
    ASSERT_GE(instances.size(), 3u) << iterations << " iterations";
    // Block 2's centre, where instance 2 puts block 0's.
    const double error = (instances[2].Apply(Eigen::Vector3d(0, 0, 0.05)) - Eigen::Vector3d(2, 0, 0.05)).norm();
    if (iterations > 0) {
      EXPECT_LT(error, 0.003);
      EXPECT_LT(instances[2].RotationAngleTo(RigidTransform::Translation({2, 0, 0})), 0.1 * M_PI / 180.0);
    } else {
      EXPECT_GT(error, 0.01);
    }
  }
  EXPECT_FALSE(CompletionOptions{.scan_alignment_iterations = -1}.Validate().ok());
  EXPECT_FALSE(CompletionOptions{.scan_alignment_voxels = 4}.Validate().ok());
  EXPECT_FALSE(CompletionOptions{.coarse_alignment = 0.5}.Validate().ok());
}

// The screen before alignment: a map 2 cm and 1 degree off still passes it (and is aligned and
// added), while maps landing between the blocks (flat plate only) or beyond the plate (nothing)
// are dropped before any alignment. With the screen off the same instances are added.
TEST_F(CompleteInstancesTest, TheScreenDropsMisplacedMapsBeforeAligningThem) {
  const RigidTransform off = RigidTransform::Translation({1.02, 0.01, 0}) *
                             RigidTransform::Orthonormalized(Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                                                             Eigen::Vector3d::Zero());
  const std::vector<RigidTransform> maps = {off, RigidTransform::Translation({0.5, 0, 0}), RigidTransform::Translation({0, 0.35, 0})};
  std::vector<std::vector<RigidTransform>> found;
  for (std::size_t screen : {std::size_t{128}, std::size_t{0}}) {
    std::vector<std::uint32_t> urshape;
    std::vector<std::int32_t> sym, inst;
    Known(urshape, sym, inst);
    std::vector<RigidTransform> instances = {RigidTransform(), RigidTransform::Translation({1, 0, 0})};
    std::vector<std::size_t> points = {urshape.size(), urshape.size()};
    auto added = CompleteInstances(cloud_, *tree_, *matcher_, maps, 0.05, 25, 0.1, {.screen_voxels = screen},
                                   {.id = 0, .base0 = UINT32_MAX, .reference = {0, 0, 0.05}, .urshape_points = &urshape,
                                    .instances = &instances, .instance_points = &points},
                                   sym, inst);
    ASSERT_TRUE(added.ok()) << added.status().ToString();
    AppendAdded(*added, instances, points);
    const CompletionStats& stats = added->stats;
    EXPECT_EQ(added->instances.size(), 2u) << "screen " << screen;  // blocks 2 and 3
    EXPECT_EQ(stats.added, 2u);
    EXPECT_EQ(stats.tried, stats.screened_out + stats.unaligned + stats.unsupported + stats.too_small + stats.added);
    if (screen > 0) {
      EXPECT_GE(stats.screened_out, 2u);
      EXPECT_EQ(stats.unsupported, 0u);  // every misplaced map was screened out
    } else {
      EXPECT_EQ(stats.screened_out, 0u);
      EXPECT_GE(stats.unsupported, 2u);
    }
    found.push_back(instances);
  }
  ASSERT_EQ(found[0].size(), found[1].size());
  for (std::size_t i = 0; i < found[0].size(); ++i)
    EXPECT_LT((found[0][i].Apply(Eigen::Vector3d(0, 0, 0.05)) - found[1][i].Apply(Eigen::Vector3d(0, 0, 0.05))).norm(), 1e-6);
  EXPECT_FALSE(CompletionOptions{.screen_relax = 0}.Validate().ok());
  EXPECT_FALSE(CompletionOptions{.screen_relax = 1.5}.Validate().ok());
}

// A block whose -x and -y faces the scanner did not see: the hidden faces' voxels are holes and
// the edges there show one face; the rest of the block is enough, and it is still added.
TEST_F(CompleteInstancesTest, AnEdgeSeenFromOneSideStillAgrees) {
  Build(true);
  std::vector<std::uint32_t> urshape;
  std::vector<std::int32_t> sym, inst;
  Known(urshape, sym, inst);
  std::vector<RigidTransform> instances = {RigidTransform(), RigidTransform::Translation({1, 0, 0})};
  std::vector<std::size_t> points = {urshape.size(), urshape.size()};
  auto added = CompleteInstances(cloud_, *tree_, *matcher_, {RigidTransform::Translation({1, 0, 0})}, 0.05, 25, 0.1,
                                 {},
                                 {.id = 0, .base0 = UINT32_MAX, .reference = {0, 0, 0.05}, .urshape_points = &urshape,
                                  .instances = &instances, .instance_points = &points},
                                 sym, inst);
  ASSERT_TRUE(added.ok()) << added.status().ToString();
  AppendAdded(*added, instances, points);
  EXPECT_EQ(added->instances.size(), 2u);
  std::size_t on_three = 0;
  for (std::size_t i = 0; i < cloud_.size(); ++i) on_three += block_[i] == 3 && sym[i] == 0 && inst[i] == 3 ? 1 : 0;
  EXPECT_GT(on_three, 0u);
}

TEST_F(CompleteInstancesTest, ClaimedTargetsAndBadInputs) {
  std::vector<std::uint32_t> urshape;
  std::vector<std::int32_t> sym, inst;
  Known(urshape, sym, inst);
  ClaimBlockTwo(sym);  // the step cannot pass through it
  std::vector<RigidTransform> instances = {RigidTransform(), RigidTransform::Translation({1, 0, 0})};
  std::vector<std::size_t> points = {urshape.size(), urshape.size()};
  const std::vector<RigidTransform> maps = {RigidTransform::Translation({1, 0, 0})};
  CompletableSymmetry s{.id = 0, .base0 = UINT32_MAX, .reference = {0, 0, 0.05}, .urshape_points = &urshape,
                        .instances = &instances, .instance_points = &points};
  auto added = CompleteInstances(cloud_, *tree_, *matcher_, maps, 0.05, 25, 0.1, {}, s, sym, inst);
  ASSERT_TRUE(added.ok());
  AppendAdded(*added, instances, points);
  EXPECT_EQ(added->instances.size(), 0u);
  EXPECT_EQ(instances.size(), 2u);
  EXPECT_EQ(CompleteInstances(cloud_, *tree_, *matcher_, maps, 0.05, 25, 0.1, {.min_support = 0}, s, sym, inst).status().code(),
            StatusCode::kInvalidArgument);
  std::vector<std::int32_t> short_labels(3, -1);
  EXPECT_EQ(CompleteInstances(cloud_, *tree_, *matcher_, maps, 0.05, 25, 0.1, {}, s, short_labels, inst).status().code(),
            StatusCode::kInvalidArgument);
  s.instances = nullptr;
  EXPECT_EQ(CompleteInstances(cloud_, *tree_, *matcher_, maps, 0.05, 25, 0.1, {}, s, sym, inst).status().code(),
            StatusCode::kInvalidArgument);
}

// Block 2 belongs to another symmetry (a door between two windows): the unit step cannot reach
// block 3, twice the step from block 1 can.
TEST_F(CompleteInstancesTest, TwiceTheStepReachesOverAnotherElement) {
  std::size_t added_with[2] = {0, 0};
  for (int doubled : {0, 1}) {
    std::vector<std::uint32_t> urshape;
    std::vector<std::int32_t> sym, inst;
    Known(urshape, sym, inst);
    ClaimBlockTwo(sym);
    std::vector<RigidTransform> instances = {RigidTransform(), RigidTransform::Translation({1, 0, 0})};
    std::vector<std::size_t> points = {urshape.size(), urshape.size()};
    const auto maps = CompletionMaps({{RigidTransform::Translation({1, 0, 0}), 3}}, Eigen::Vector3d(2, 0, 0), 0.05,
                                     static_cast<std::size_t>(doubled));
    ASSERT_EQ(maps.size(), static_cast<std::size_t>(1 + doubled));
    auto added = CompleteInstances(cloud_, *tree_, *matcher_, maps, 0.05, 25, 0.1, {},
                                   {.id = 0, .base0 = UINT32_MAX, .reference = {0, 0, 0.05}, .urshape_points = &urshape,
                                    .instances = &instances, .instance_points = &points},
                                   sym, inst);
    ASSERT_TRUE(added.ok()) << added.status().ToString();
    AppendAdded(*added, instances, points);
    added_with[doubled] = added->instances.size();
    if (doubled == 1) {
      ASSERT_EQ(instances.size(), 3u);
      EXPECT_NEAR(instances[2].translation().x(), 3.0, 1e-3);
      std::size_t on_three = 0;
      for (std::size_t i = 0; i < cloud_.size(); ++i) on_three += block_[i] == 3 && sym[i] == 0 && inst[i] == 2 ? 1 : 0;
      EXPECT_GT(on_three, 0u);
    }
  }
  EXPECT_EQ(added_with[0], 0u);
  EXPECT_EQ(added_with[1], 1u);
}

// Twice a lattice step is tried after every map; not twice an offset seen once or twice (copies
// at random places), a reflection, a turn, or a step whose double is already a map.
TEST(CompletionMapsTest, DoublesTheCommonStepsOnly) {
  const RigidTransform bay = RigidTransform::Translation({2.5, 0, 0}), floor = RigidTransform::Translation({0, 0, 3});
  const RigidTransform mirror = RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), 1.0);
  const RigidTransform turn = RigidTransform::Orthonormalized(
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d::Zero());
  const RigidTransform once = RigidTransform::Translation({0.7, 0.3, 0});
  const std::vector<std::pair<RigidTransform, int>> relations = {
      {bay, 9}, {mirror, 6}, {turn, 5}, {floor, 4}, {RigidTransform::Translation({0, 0, 6.01}), 2}, {once, 2}};
  const Eigen::Vector3d centre(5, 0, 5);
  const auto maps = CompletionMaps(relations, centre, 0.05, 8);
  ASSERT_EQ(maps.size(), relations.size() + 1);  // twice the bay; twice the floor is there already
  for (std::size_t i = 0; i < relations.size(); ++i)
    EXPECT_LT((maps[i].Apply(centre) - relations[i].first.Apply(centre)).norm(), 1e-12);
  EXPECT_LT((maps.back().translation() - Eigen::Vector3d(5, 0, 0)).norm(), 1e-12);
  EXPECT_EQ(CompletionMaps(relations, centre, 0.05, 0).size(), relations.size());
}

// Three bays 2.5 apart, the last two mirrored about the plane between them: the relations are the
// bay step both ways, the mirror, and the mirror composed with the step, each counted once per
// ordered pair that shows it.
TEST(RelationsBetweenInstancesTest, RepeatedMapsAreMergedAndCounted) {
  const RigidTransform step = RigidTransform::Translation({2.5, 0, 0});
  const RigidTransform mirror = RigidTransform::PlaneReflection({1, 0, 0}, 3.75);  // x -> 7.5 - x
  const std::vector<RigidTransform> bays = {RigidTransform(), step, step * step};
  std::vector<std::pair<RigidTransform, int>> relations;
  const Eigen::Vector3d centre(1.25, 0, 0);
  RelationsBetweenInstances(bays, Eigen::Vector3d::Zero(), centre, 0.1, 8, relations);
  // 0->1 and 1->2 are +step, 1->0 and 2->1 are -step, 0->2 and 2->0 are +-2 steps.
  ASSERT_EQ(relations.size(), 4u);
  auto count_of = [&](const RigidTransform& t) {
    for (const auto& [r, n] : relations)
      if (r.is_reflection() == t.is_reflection() && (r.Apply(centre) - t.Apply(centre)).norm() < 1e-9) return n;
    return 0;
  };
  EXPECT_EQ(count_of(step), 2);
  EXPECT_EQ(count_of(step.Inverse()), 2);
  EXPECT_EQ(count_of(step * step), 1);
  // One neighbour each: the two-step maps are never formed.
  std::vector<std::pair<RigidTransform, int>> nearest_only;
  RelationsBetweenInstances(bays, Eigen::Vector3d::Zero(), centre, 0.1, 1, nearest_only);
  for (const auto& [r, n] : nearest_only) EXPECT_LT((r.Apply(centre) - centre).norm(), 2.6);
  // A mirrored instance: its maps to the others are reflections, merged with what is there.
  RelationsBetweenInstances({RigidTransform(), mirror}, Eigen::Vector3d::Zero(), centre, 0.1, 8, relations);
  EXPECT_EQ(count_of(mirror), 2);  // the mirror is its own inverse
  EXPECT_EQ(relations.size(), 5u);
}

}  // namespace
}  // namespace symscan
