// WritePcd: PCD v0.7 with DATA binary: x y z [normal_x normal_y normal_z] [intensity] [rgb].
// The VIEWPOINT line holds the scanner position when known. Positions are relative to the
// cloud's origin (PCD has no origin field; it is written in a comment).
#pragma once

#include <string>

#include "engine/core/point_cloud.h"
#include "engine/core/status.h"

namespace symscan {

Status WritePcd(const std::string& path, const PointCloud& cloud);

}  // namespace symscan
