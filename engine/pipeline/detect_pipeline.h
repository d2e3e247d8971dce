// RunDetect: `symscan detect` in-process: features (see RunFeatures), then partial symmetry
// detection (thesis chapter 4) and, optionally, symmetry-enhanced reconstruction (4.6).
#pragma once

#include <optional>

#include "engine/pipeline/features_pipeline.h"
#include "engine/symmetry/detect_symmetries.h"
#include "engine/symmetry/global_reflections.h"

namespace symscan {

struct DetectOptions {
  FeaturesOptions features = {};
  SymmetryDetectionOptions symmetry = {};
  GlobalReflectionOptions global_reflections = {};  // mirror planes of the whole scan
  bool reconstruct = false;  // --reconstruct
  Status Validate() const;
};

struct DetectResult {
  FeaturesResult features;           // the processed (Z-ordered) cloud and its lines/bases
  SymmetryDetection detection;       // per point of features.cloud
  GlobalReflectionResult global_reflections;  // when options.global_reflections.enabled
  std::optional<PointCloud> reconstructed;
  std::vector<StageTiming> timings;  // detection stages (features' own are in features.timings)
  double peak_memory_mb = 0;
};

StatusOr<DetectResult> RunDetect(ScanData input, const DetectOptions& options, Progress& progress = NullProgress());

}  // namespace symscan
