// DetectionStateScene: a DetectionState over a small generated scan for the tests of the
// detection's stages (tests/engine/symmetry/detection_state_test.cpp, outer_loop_stage_test.cpp,
// lattice_stage_test.cpp, mirror_stage_test.cpp, finish_detection_test.cpp), keeping together
// everything the state references; and BoxRow, a row of identical boxes with a known lattice.
#pragma once

#include <memory>
#include <utility>
#include <vector>

#include "engine/symmetry/detection_state.h"
#include "tests/support/scan_features.h"
#include "tests/support/synthetic_shapes.h"

namespace symscan::testing {

class DetectionStateScene {
 public:
  // Line features from the features pipeline on `cloud` (the state's cloud is its Z-ordered copy).
  static StatusOr<std::unique_ptr<DetectionStateScene>> WithFeatures(PointCloud cloud, const FeaturesOptions& features,
                                                                     const SymmetryDetectionOptions& options = {}) {
    std::unique_ptr<DetectionStateScene> s(new DetectionStateScene(options));
    SYMSCAN_ASSIGN_OR_RETURN(s->scan_, ComputeScanFeatures(std::move(cloud), features));
    SYMSCAN_ASSIGN_OR_RETURN(s->state_, DetectionState::Create(s->scan_->result.cloud, *s->scan_->tree, *s->scan_->features,
                                                               s->options_, s->progress));
    return s;
  }
  // No line features at all (no samples, graph or bases), at eps_res `epsilon_res`.
  static StatusOr<std::unique_ptr<DetectionStateScene>> WithoutFeatures(PointCloud cloud, double epsilon_res,
                                                                        const SymmetryDetectionOptions& options = {}) {
    std::unique_ptr<DetectionStateScene> s(new DetectionStateScene(options));
    s->cloud_ = std::move(cloud);
    s->tree_ = std::make_unique<KdTree>(s->cloud_.positions);
    s->features_ = std::make_unique<LineFeatures>(LineFeatures{s->samples_, s->graph_, s->bases_, epsilon_res, 6 * epsilon_res, 1});
    SYMSCAN_ASSIGN_OR_RETURN(s->state_, DetectionState::Create(s->cloud_, *s->tree_, *s->features_, s->options_, s->progress));
    return s;
  }

  DetectionState& state() { return *state_; }
  const PointCloud& cloud() const { return scan_ ? scan_->result.cloud : cloud_; }
  Progress progress;  // the state's; RequestStop() it to test cancellation

 private:
  explicit DetectionStateScene(const SymmetryDetectionOptions& options) : options_(options) {}

  const SymmetryDetectionOptions options_;
  std::unique_ptr<ScanFeatures> scan_;  // WithFeatures
  PointCloud cloud_;                    // WithoutFeatures, with what LineFeatures references
  std::unique_ptr<KdTree> tree_;
  std::vector<LineSample> samples_;
  FeatureGraph graph_;
  std::vector<Base> bases_;
  std::unique_ptr<LineFeatures> features_;
  std::unique_ptr<DetectionState> state_;
};

// `boxes` boxes of 0.4 x 0.25 x 0.2 m (1 cm sampling), box b at (b x step, 0, 0).
inline PointCloud BoxRow(int boxes, double step, std::uint64_t seed = 1) {
  PointCloud row;
  for (int b = 0; b < boxes; ++b) {
    const PointCloud box = SampleBox({0.4, 0.25, 0.2}, {.spacing = 0.01, .seed = seed + static_cast<std::uint64_t>(b)});
    for (std::size_t i = 0; i < box.size(); ++i) {
      row.positions.push_back(box.positions[i] + Eigen::Vector3f(static_cast<float>(b * step), 0, 0));
      row.normals.push_back(box.normals[i]);
    }
  }
  return row;
}

}  // namespace symscan::testing
