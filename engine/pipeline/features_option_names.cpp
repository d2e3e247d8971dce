#include "engine/pipeline/features_option_names.h"

namespace symscan {

StatusOr<NormalsMode> ParseNormalsMode(const std::string& name) {
  for (NormalsMode m : {NormalsMode::kAuto, NormalsMode::kEstimate})
    if (name == NormalsModeName(m)) return m;
  return InvalidArgumentError("must be 'auto' or 'estimate', got '" + name + "'");
}

const char* NormalsModeName(NormalsMode mode) { return mode == NormalsMode::kEstimate ? "estimate" : "auto"; }

StatusOr<MeshLinesMode> ParseMeshLinesMode(const std::string& name) {
  for (MeshLinesMode m : {MeshLinesMode::kExact, MeshLinesMode::kMls})
    if (name == MeshLinesModeName(m)) return m;
  return InvalidArgumentError("must be 'exact' or 'mls', got '" + name + "'");
}

const char* MeshLinesModeName(MeshLinesMode mode) { return mode == MeshLinesMode::kMls ? "mls" : "exact"; }

}  // namespace symscan
