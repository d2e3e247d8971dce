// NothingFoundReason: why a detection found no symmetry, in a sentence a user can act on. The
// first stage of the funnel that came up empty names the cause: no feature lines, too few
// bases, no line candidate, candidates whose geometry did not agree, symmetries smaller than
// min_points, or only a global symmetry (kept as a relation). Written to result.json as
// "nothing_found" and printed by `symscan detect`.
#pragma once

#include <string>

#include "engine/pipeline/detect_pipeline.h"

namespace symscan {

// Empty when the detection found at least one symmetry.
std::string NothingFoundReason(const DetectResult& result, const DetectOptions& options);

}  // namespace symscan
