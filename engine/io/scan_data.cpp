#include "engine/io/scan_data.h"

#include <cmath>
#include <sstream>

namespace symscan {

Status ReadOptions::Validate() const {
  if (max_points < 1) return InvalidArgumentError("max_points must be >= 1, got 0");
  if (max_faces < 1) return InvalidArgumentError("max_faces must be >= 1, got 0");
  if (origin && !origin->allFinite()) return InvalidArgumentError("origin must be finite");
  if (!(auto_origin_threshold > 0) || !std::isfinite(auto_origin_threshold)) {
    std::ostringstream got;
    got << auto_origin_threshold;
    return InvalidArgumentError("auto_origin_threshold must be a finite value > 0, got " + got.str());
  }
  return Status::Ok();
}

}  // namespace symscan
