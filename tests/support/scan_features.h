// ComputeScanFeatures: what the symmetry stages' tests start from -- a scan's line features
// (RunFeatures), its k-d tree and the validation index on it -- built in one call and kept
// together (LineFeatures and ValidationIndex reference the others).
#pragma once

#include <cstdint>
#include <memory>

#include "engine/core/point_cloud.h"
#include "engine/core/status.h"
#include "engine/pipeline/features_pipeline.h"
#include "engine/spatial/kd_tree.h"
#include "engine/symmetry/geometric_validation.h"
#include "engine/symmetry/line_features.h"

namespace symscan::testing {

struct ScanFeatures {
  FeaturesResult result;                     // result.cloud is the Z-ordered scan; input_index maps back
  std::unique_ptr<KdTree> tree;              // on result.cloud
  std::unique_ptr<LineFeatures> features;    // references result
  std::unique_ptr<ValidationIndex> index;    // references result.cloud and tree
};

StatusOr<std::unique_ptr<ScanFeatures>> ComputeScanFeatures(PointCloud cloud, const FeaturesOptions& options,
                                                            const ValidationOptions& validation = {},
                                                            std::uint64_t index_seed = 18);

}  // namespace symscan::testing
