// WritePly: binary little-endian PLY point clouds with extra per-point properties, laid out so
// CloudCompare and MeshLab open them (extra scalars appear as scalar fields).
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/core/status.h"

namespace symscan {

// One extra vertex property: a float or int32 column with one value per point.
struct PlyProperty {
  std::string name;
  std::variant<std::vector<float>, std::vector<std::int32_t>> values;
};

struct PlyWriteOptions {
  bool write_normals = true;     // nx ny nz when the cloud has normals
  bool write_colors = true;      // red green blue (uchar) when present
  bool write_intensity = true;   // float intensity when present
  std::vector<std::string> comments = {};
  // Positions as double, absolute (origin + position), with no `comment origin` line: viewers
  // that ignore the comment (CloudCompare, MeshLab, Open3D) then overlay the file on its
  // source. Otherwise float32 relative to the origin, which the comment records.
  bool absolute = false;
};

// Writes `cloud` (positions relative to its origin; the origin goes into a comment) plus
// `extra` columns. Fails with INVALID_ARGUMENT if a column's length differs from the point
// count, or INTERNAL on an I/O error. Writes to a temporary file, then renames.
Status WritePly(const std::string& path, const PointCloud& cloud, const std::vector<PlyProperty>& extra = {},
                const PlyWriteOptions& options = {});

}  // namespace symscan
