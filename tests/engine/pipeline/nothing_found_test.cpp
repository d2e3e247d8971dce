#include "engine/pipeline/nothing_found.h"

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

// A result that got as far as `bases` bases with the given funnel.
DetectResult Funnel(std::size_t bases, const DetectionFunnel& funnel) {
  DetectResult r;
  r.features.cloud.positions.assign(5000, Eigen::Vector3f::Zero());
  r.features.lines.resize(200);
  r.features.bases.resize(bases);
  r.features.epsilon_res.value = 0.01;
  r.detection.funnel = funnel;
  r.detection.funnel.bases = bases;
  return r;
}

TEST(NothingFoundTest, SmoothSphereHasNoFeatureLines) {
  ScanData in;
  in.cloud = testing::SampleSphere(0.5, {.spacing = 0.01, .seed = 3});
  in.cloud.normals.clear();
  auto r = RunDetect(std::move(in), {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->detection.symmetries.empty());
  const std::string why = NothingFoundReason(*r, {});
  EXPECT_NE(why.find("no feature lines"), std::string::npos) << why;
  EXPECT_NE(why.find("eps_feat"), std::string::npos) << why;
}

TEST(NothingFoundTest, EachStageOfTheFunnelNamesItsCause) {
  const DetectOptions o;
  EXPECT_NE(NothingFoundReason(Funnel(1, {}), o).find("1 base(s)"), std::string::npos);
  EXPECT_NE(NothingFoundReason(Funnel(40, {}), o).find("matched no base"), std::string::npos);
  const std::string flat = NothingFoundReason(Funnel(40, {.line_candidates = 12, .validations = 9, .evidence_rejected = 4}), o);
  EXPECT_NE(flat.find("12 line candidates (9 validated)"), std::string::npos) << flat;
  EXPECT_NE(flat.find("4 matched only on flat geometry"), std::string::npos) << flat;
  const std::string small =
      NothingFoundReason(Funnel(40, {.line_candidates = 12, .validations = 9, .grew = 3, .below_min_points = 2, .largest_cover = 640}), o);
  EXPECT_NE(small.find("largest covered 640 points, fewer than min_points = 1000"), std::string::npos) << small;
  const std::string global = NothingFoundReason(Funnel(40, {.line_candidates = 5, .validations = 5, .grew = 1, .deferred_global = 1}), o);
  EXPECT_NE(global.find("global symmetry"), std::string::npos) << global;
}

TEST(NothingFoundTest, EmptyWhenSomethingWasFound) {
  DetectResult r = Funnel(1, {});
  r.detection.symmetries.resize(1);
  EXPECT_TRUE(NothingFoundReason(r, {}).empty());
  DetectResult none;
  EXPECT_NE(NothingFoundReason(none, {}).find("no points"), std::string::npos);
}

}  // namespace
}  // namespace symscan
