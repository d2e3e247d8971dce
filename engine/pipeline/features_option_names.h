// The names of FeaturesOptions' modes as users write them (CLI --normals / --mesh-lines, the
// API's parameters.normals / parameters.mesh_lines): one table for every layer.
#pragma once

#include <string>

#include "engine/core/status.h"
#include "engine/pipeline/features_pipeline.h"

namespace symscan {

// "auto" | "estimate"; anything else is INVALID_ARGUMENT "must be 'auto' or 'estimate', got '...'"
// (the caller puts the setting's name in front, as for ParseSpacingStatistic).
StatusOr<NormalsMode> ParseNormalsMode(const std::string& name);
const char* NormalsModeName(NormalsMode mode);

// "exact" | "mls"; anything else is INVALID_ARGUMENT "must be 'exact' or 'mls', got '...'".
StatusOr<MeshLinesMode> ParseMeshLinesMode(const std::string& name);
const char* MeshLinesModeName(MeshLinesMode mode);

}  // namespace symscan
