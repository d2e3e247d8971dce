// DetectSlippageKeypoints on shapes with a known answer: a box has its keypoints at its eight
// corners (faces and edges are slippable), fully slippable shapes (plane, sphere, cylinder)
// have none and say why, keypoints follow a rigid motion of the shape (repeatability under
// noise, thesis 3.4.1), results are the same for the same seed, and bad input is named.
#include "engine/keypoints/slippage_keypoints.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "engine/core/threading.h"
#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

std::vector<Eigen::Vector3f> BoxCorners(const Eigen::Vector3d& size) {
  std::vector<Eigen::Vector3f> c;
  for (int i = 0; i < 8; ++i)
    c.emplace_back(i & 1 ? size.x() : 0.0, i & 2 ? size.y() : 0.0, i & 4 ? size.z() : 0.0);  // SampleBox spans [0, size]
  return c;
}

double Nearest(const Eigen::Vector3f& p, const std::vector<Eigen::Vector3f>& set) {
  double best = 1e30;
  for (const auto& q : set) best = std::min(best, static_cast<double>((p - q).norm()));
  return best;
}

TEST(SlippageKeypointsTest, ABoxHasItsKeypointsAtItsCorners) {
  const Eigen::Vector3d size(1.0, 0.8, 0.6);
  const PointCloud box = testing::SampleBox(size, {.spacing = 0.01});
  auto r = DetectSlippageKeypoints(box, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const auto corners = BoxCorners(size);
  ASSERT_FALSE(r->keypoints.empty()) << r->why_none;
  // Every keypoint is at a corner (within its own scale), and every corner has one.
  for (const Keypoint& k : r->keypoints)
    EXPECT_LT(Nearest(k.position, corners), 1.5 * k.scale) << k.position.transpose() << " scale " << k.scale;
  std::vector<Eigen::Vector3f> found;
  for (const Keypoint& k : r->keypoints) found.push_back(k.position);
  for (const auto& c : corners) EXPECT_LT(Nearest(c, found), 0.15) << "corner " << c.transpose();
  for (const Keypoint& k : r->keypoints) {
    EXPECT_GT(k.response, 0.01f);
    EXPECT_NEAR(k.normal.norm(), 1.0f, 1e-3f);
  }
}

TEST(SlippageKeypointsTest, SlippableShapesHaveNoneAndSayWhy) {
  for (const auto& [name, cloud] : std::vector<std::pair<std::string, PointCloud>>{
           {"plane", testing::SamplePlane(2, 2, {.spacing = 0.01})},
           {"sphere", testing::SampleSphere(0.5, {.spacing = 0.01})},
           {"cylinder", testing::SampleCylinder(0.3, 1.0, false, {.spacing = 0.01})}}) {
    auto r = DetectSlippageKeypoints(cloud, {});
    ASSERT_TRUE(r.ok()) << name << ": " << r.status().ToString();
    EXPECT_TRUE(r->keypoints.empty()) << name << ": " << r->keypoints.size() << " keypoints";
    EXPECT_NE(r->why_none.find("slippable"), std::string::npos) << name << ": " << r->why_none;
  }
}

TEST(SlippageKeypointsTest, KeypointsFollowARigidMotionUnderNoise) {
  const Eigen::Vector3d size(1.0, 0.8, 0.6);
  const PointCloud a = testing::SampleBox(size, {.spacing = 0.01, .seed = 1});
  PointCloud b = testing::SampleBox(size, {.spacing = 0.01, .noise = 0.002, .seed = 2});
  const Eigen::Matrix3f rot = Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3f t(0.3f, -0.2f, 0.5f);
  for (auto& p : b.positions) p = rot * p + t;
  for (auto& n : b.normals) n = rot * n;
  auto ka = DetectSlippageKeypoints(a, {});
  auto kb = DetectSlippageKeypoints(b, {});
  ASSERT_TRUE(ka.ok() && kb.ok());
  ASSERT_FALSE(ka->keypoints.empty());
  // Thesis 3.4.1: repeated when a keypoint of the other copy lies within sigma / 2 and its
  // scale differs by less than one octave.
  int repeated = 0;
  for (const Keypoint& k : ka->keypoints) {
    const Eigen::Vector3f moved = rot * k.position + t;
    for (const Keypoint& o : kb->keypoints)
      if ((o.position - moved).norm() < 0.5 * k.scale && std::abs(std::log2(o.scale / k.scale)) < 1) {
        ++repeated;
        break;
      }
  }
  EXPECT_GE(repeated, static_cast<int>(0.75 * ka->keypoints.size())) << repeated << " of " << ka->keypoints.size();
}

TEST(SlippageKeypointsTest, TheSameSeedGivesTheSameKeypointsAtAnyThreadCount) {
  const PointCloud box = testing::SampleBox({1.0, 0.8, 0.6}, {.spacing = 0.012});
  StatusOr<KeypointResult> one = InternalError(""), many = InternalError("");
  ThreadLimit(1).Run([&] { one = DetectSlippageKeypoints(box, {.seed = 3}); });
  ThreadLimit(8).Run([&] { many = DetectSlippageKeypoints(box, {.seed = 3}); });
  ASSERT_TRUE(one.ok() && many.ok());
  ASSERT_FALSE(one->keypoints.empty());
  ASSERT_EQ(one->keypoints.size(), many->keypoints.size());
  for (std::size_t i = 0; i < one->keypoints.size(); ++i) {
    EXPECT_EQ(one->keypoints[i].position, many->keypoints[i].position);
    EXPECT_EQ(one->keypoints[i].scale, many->keypoints[i].scale);
  }
  auto other = DetectSlippageKeypoints(box, {.seed = 4});  // another subsampling, the same corners
  ASSERT_TRUE(other.ok());
  EXPECT_FALSE(other->keypoints.empty());
}

TEST(SlippageKeypointsTest, ZeroNormalsInTheFileAreReplaced) {
  PointCloud box = testing::SampleBox({1.0, 0.8, 0.6}, {.spacing = 0.012});
  for (std::size_t i = 0; i < box.size(); i += 7) box.normals[i] = Eigen::Vector3f::Zero();
  auto r = DetectSlippageKeypoints(box, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_FALSE(r->keypoints.empty());
  for (const Keypoint& k : r->keypoints) {
    EXPECT_TRUE(k.position.allFinite());
    EXPECT_NEAR(k.normal.norm(), 1.0f, 1e-3f);
  }
}

TEST(SlippageKeypointsTest, BadInputIsNamed) {
  PointCloud few;
  for (int i = 0; i < 10; ++i) few.positions.emplace_back(i, 0, 0);
  auto too_few = DetectSlippageKeypoints(few, {});
  EXPECT_EQ(too_few.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(too_few.status().message().find("at least 50"), std::string::npos) << too_few.status().message();
  const PointCloud box = testing::SampleBox({1, 1, 1}, {.spacing = 0.05});
  auto scales = DetectSlippageKeypoints(box, {.scales = 0});
  EXPECT_EQ(scales.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(scales.status().message().find("scales"), std::string::npos) << scales.status().message();
  auto factor = DetectSlippageKeypoints(box, {.scale_factor = 1.0});
  EXPECT_EQ(factor.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(factor.status().message().find("scale factor"), std::string::npos) << factor.status().message();
}

}  // namespace
}  // namespace symscan
