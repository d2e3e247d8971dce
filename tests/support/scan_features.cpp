#include "tests/support/scan_features.h"

#include <utility>

namespace symscan::testing {

StatusOr<std::unique_ptr<ScanFeatures>> ComputeScanFeatures(PointCloud cloud, const FeaturesOptions& options,
                                                            const ValidationOptions& validation, std::uint64_t index_seed) {
  ScanData in;
  in.cloud = std::move(cloud);
  SYMSCAN_ASSIGN_OR_RETURN(FeaturesResult result, RunFeatures(std::move(in), options));
  auto s = std::make_unique<ScanFeatures>();
  s->result = std::move(result);
  const FeaturesResult& f = s->result;
  const Bounds b = ComputeBounds(f.cloud.positions);
  s->features = std::make_unique<LineFeatures>(
      LineFeatures{f.lines, f.graph, f.bases, f.epsilon_res.value, f.epsilon_feat, b.diagonal()});
  s->tree = std::make_unique<KdTree>(f.cloud.positions);
  SYMSCAN_ASSIGN_OR_RETURN(s->index, BuildValidationIndex(f.cloud, *s->tree, validation, f.epsilon_res.value, index_seed));
  return s;
}

}  // namespace symscan::testing
