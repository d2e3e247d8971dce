#include "engine/matching/base_matching.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace symscan {
namespace {

Base MakeBase(const Eigen::Vector3f& corner, const Eigen::Matrix3f& frame) {
  Base b;
  b.corner = corner;
  b.frame = frame;
  return b;
}

TEST(BaseMatchingTest, AlignBasesMapsFramesAndDetectsMirrors) {
  Base a, b;
  a.corner = {1, 2, 3};
  a.frame = Eigen::Matrix3f::Identity();
  b.corner = {-1, 0, 5};
  b.frame = Eigen::AngleAxisf(0.5f, Eigen::Vector3f(1, 1, 0).normalized()).toRotationMatrix();
  const RigidTransform t = AlignBases(a, b);
  EXPECT_FALSE(t.is_reflection());
  EXPECT_TRUE(t.Apply(a.corner.cast<double>()).isApprox(b.corner.cast<double>(), 1e-6));
  EXPECT_TRUE(t.linear().cast<float>().isApprox(b.frame, 1e-5f));
  Base m = b;
  m.frame.col(2) = -m.frame.col(2);  // opposite handedness
  EXPECT_TRUE(AlignBases(a, m).is_reflection());
  BaseDescriptor d1{.curvature_a = 0, .curvature_b = 2, .surface_curvature = 1, .angle = 1.5f, .both_straight = false};
  BaseDescriptor d2 = d1;
  const BaseMatchOptions o{.curvature_tolerance = 0.5};
  EXPECT_TRUE(DescriptorsMatch(d1, d2, o));
  d2.curvature_b = 2.6f;
  EXPECT_FALSE(DescriptorsMatch(d1, d2, o));
  BaseDescriptor s1{.angle = 1.5f, .both_straight = true}, s2{.angle = 1.2f, .both_straight = true};
  EXPECT_FALSE(DescriptorsMatch(s1, s2, o));
  s2.angle = 1.45f;
  EXPECT_TRUE(DescriptorsMatch(s1, s2, o));
}

TEST(BaseMatchingTest, AlignBasesMapsEveryAxisAndCorner) {
  const Base a = MakeBase({0.5f, -1, 2}, Eigen::AngleAxisf(1.1f, Eigen::Vector3f(0, 1, 2).normalized()).toRotationMatrix());
  const Base b = MakeBase({3, 4, -5}, Eigen::AngleAxisf(-2.0f, Eigen::Vector3f(1, 0, 0)).toRotationMatrix());
  const RigidTransform t = AlignBases(a, b);
  for (int k = 0; k < 3; ++k)
    EXPECT_TRUE(t.ApplyToVector(a.frame.col(k).cast<double>()).isApprox(b.frame.col(k).cast<double>(), 1e-5)) << k;
  EXPECT_LT((t.Apply(a.corner.cast<double>()) - b.corner.cast<double>()).norm(), 1e-5);
  // A point in a's frame lands at the same frame coordinates in b's.
  const Eigen::Vector3d local(0.3, -0.7, 0.2);
  const Eigen::Vector3d in_a = a.corner.cast<double>() + a.frame.cast<double>() * local;
  const Eigen::Vector3d in_b = b.corner.cast<double>() + b.frame.cast<double>() * local;
  EXPECT_LT((t.Apply(in_a) - in_b).norm(), 1e-5);
  // The reverse alignment is the inverse, and alignments compose.
  const RigidTransform back = AlignBases(b, a);
  EXPECT_LT(((back * t).matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-5);
  const Base c = MakeBase({-1, 0, 1}, Eigen::AngleAxisf(0.4f, Eigen::Vector3f(0, 0, 1)).toRotationMatrix());
  EXPECT_LT(((AlignBases(b, c) * t).matrix() - AlignBases(a, c).matrix()).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(BaseMatchingTest, OppositeHandednessGivesAReflectionThatStillMapsTheBase) {
  const Base a = MakeBase({1, 1, 1}, Eigen::Matrix3f::Identity());
  Eigen::Matrix3f swapped;  // axes 1 and 2 exchanged: a left-handed frame
  swapped << 0, 1, 0, 1, 0, 0, 0, 0, 1;
  const Base m = MakeBase({-1, 1, 1}, swapped);
  const RigidTransform t = AlignBases(a, m);
  EXPECT_TRUE(t.is_reflection());
  EXPECT_NEAR(t.linear().determinant(), -1.0, 1e-9);
  EXPECT_LT((t.Apply(a.corner.cast<double>()) - m.corner.cast<double>()).norm(), 1e-6);
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(t.ApplyToVector(a.frame.col(k).cast<double>()).isApprox(swapped.col(k).cast<double>(), 1e-6));
  EXPECT_FALSE(AlignBases(m, m).is_reflection());
}

TEST(BaseMatchingTest, SlightlyNonOrthonormalFramesGiveARigidTransform) {
  Eigen::Matrix3f noisy = Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 1, 1).normalized()).toRotationMatrix();
  noisy(0, 1) += 1e-3f;
  const RigidTransform t = AlignBases(MakeBase({0, 0, 0}, Eigen::Matrix3f::Identity()), MakeBase({1, 2, 3}, noisy));
  EXPECT_LT((t.linear().transpose() * t.linear() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_FALSE(t.is_reflection());
}

TEST(BaseMatchingTest, EachDescriptorEntryMustAgree) {
  const BaseMatchOptions o{.curvature_tolerance = 0.1, .angle_tolerance = 0.2};
  const BaseDescriptor d{.curvature_a = 1, .curvature_b = 2, .surface_curvature = 3, .angle = 0.5f, .both_straight = false};
  EXPECT_TRUE(DescriptorsMatch(d, d, o));
  BaseDescriptor e = d;
  e.curvature_a = 1.15f;
  EXPECT_FALSE(DescriptorsMatch(d, e, o));
  EXPECT_FALSE(DescriptorsMatch(e, d, o));  // symmetric
  e = d;
  e.curvature_a = 1.05f;
  EXPECT_TRUE(DescriptorsMatch(d, e, o));
  e = d;
  e.surface_curvature = 2.85f;
  EXPECT_FALSE(DescriptorsMatch(d, e, o));
  e = d;
  e.angle = 1.5f;  // the angle counts only when both lines are straight
  EXPECT_TRUE(DescriptorsMatch(d, e, o));
  e = d;
  e.both_straight = true;  // a straight pair never matches a curved one
  EXPECT_FALSE(DescriptorsMatch(d, e, o));
  EXPECT_FALSE(DescriptorsMatch(e, d, o));
  BaseDescriptor s = e;
  s.angle = 0.65f;
  EXPECT_TRUE(DescriptorsMatch(e, s, o));
  s.angle = 0.75f;
  EXPECT_FALSE(DescriptorsMatch(e, s, o));
}

TEST(BaseMatchingTest, LineNormalsInTheFrameCountOnlyWhenANormalToleranceIsSet) {
  BaseDescriptor a{.angle = 1.5f, .both_straight = true};
  a.normal_a = Eigen::Vector3f(0, 0.6f, 0.8f);
  a.normal_b = Eigen::Vector3f(0.6f, 0, 0.8f);
  BaseDescriptor b = a;
  b.normal_b = Eigen::Vector3f(0, 0, 1);  // the same corner angle on a crease of another dihedral angle
  const BaseMatchOptions thesis{.curvature_tolerance = 0.1};
  EXPECT_TRUE(DescriptorsMatch(a, b, thesis));
  const BaseMatchOptions exact{.curvature_tolerance = 0.1, .normal_tolerance = 0.035};
  EXPECT_FALSE(DescriptorsMatch(a, b, exact));
  EXPECT_FALSE(DescriptorsMatch(b, a, exact));
  b.normal_b = a.normal_b + Eigen::Vector3f(0.02f, 0, -0.02f);  // about 1.6 degrees off
  EXPECT_TRUE(DescriptorsMatch(a, b, exact));
  b.normal_a = a.normal_a + Eigen::Vector3f(0, 0.04f, 0);
  EXPECT_FALSE(DescriptorsMatch(a, b, exact));
  for (const double n : {-0.01, 2.01, std::numeric_limits<double>::quiet_NaN()}) {
    const Status s = BaseMatchOptions{.curvature_tolerance = 0.1, .normal_tolerance = n}.Validate();
    EXPECT_EQ(s.message(), "BaseMatchOptions.normal_tolerance must be in [0, 2]") << n;
  }
}

TEST(BaseMatchingTest, OptionsAreCheckedByName) {
  EXPECT_TRUE((BaseMatchOptions{.curvature_tolerance = 0.01}.Validate().ok()));
  EXPECT_TRUE((BaseMatchOptions{.curvature_tolerance = 0.01, .angle_tolerance = M_PI / 2}.Validate().ok()));
  for (const double c : {0.0, -0.1, std::numeric_limits<double>::quiet_NaN()}) {
    const Status s = BaseMatchOptions{.curvature_tolerance = c}.Validate();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << c;
    EXPECT_EQ(s.message(), "BaseMatchOptions.curvature_tolerance must be > 0") << c;
  }
  EXPECT_EQ(BaseMatchOptions{}.Validate().code(), StatusCode::kInvalidArgument);  // no default tolerance
  for (const double a : {0.0, -0.2, M_PI / 2 + 1e-6, std::numeric_limits<double>::quiet_NaN()}) {
    const Status s = BaseMatchOptions{.curvature_tolerance = 0.01, .angle_tolerance = a}.Validate();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << a;
    EXPECT_EQ(s.message(), "BaseMatchOptions.angle_tolerance must be in (0, pi/2]") << a;
  }
}

}  // namespace
}  // namespace symscan
