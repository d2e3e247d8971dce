// Geometric validation (thesis 4.4) on the glyph plate with the generator's true transforms.
#include "engine/symmetry/geometric_validation.h"

#include <gtest/gtest.h>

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

TEST_F(ValidationTest, BadArguments) {
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), {}, 0.009, {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), TrueTransforms(), -1, {}).status().code(), StatusCode::kInvalidArgument);
  ValidationOptions o;
  o.max_outlier_fraction = 1.5;
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {}, Reference(), TrueTransforms(), 0.009, o).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ValidateSymmetry(plate_.cloud, *tree_, {1, 2}, Reference(), TrueTransforms(), 0.009, {}).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
