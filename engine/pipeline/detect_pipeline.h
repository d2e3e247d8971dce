// RunDetect: `symscan detect` in-process: features (see RunFeatures), then partial symmetry
// detection (thesis chapter 4) and, optionally, symmetry-enhanced reconstruction (4.6).
#pragma once

#include <optional>

#include "engine/pipeline/features_pipeline.h"
#include "engine/symmetry/detect_symmetries.h"
#include "engine/symmetry/global_reflections.h"
#include "engine/symmetry/snap_reflections.h"

namespace symscan {

struct DetectOptions {
  FeaturesOptions features = {};
  SymmetryDetectionOptions symmetry = {};
  GlobalReflectionOptions global_reflections = {};  // mirror planes of the whole scan
  ReflectionSnapOptions reflection_snap = {};       // mirrored instances onto those planes
  bool reconstruct = false;  // --reconstruct
  // INVALID_ARGUMENT naming the setting as users write it (engine/pipeline/detect_options_validate.cpp):
  // max_outer [1, 100000], min_points >= 1, max_failed_rounds [1, 1000], inner_trials
  // (symmetry.inner.trials) [1, 100000], candidates (symmetry.candidates.candidates) [1, 1000],
  // lattice_rounds (symmetry.lattice.rounds) [0, 1000], min_match_score finite and >= 0; then
  // every option struct's own Validate().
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
