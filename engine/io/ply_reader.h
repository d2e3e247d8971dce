// ReadPly: Stanford PLY point clouds and meshes, ascii and binary (little and big endian).
// Reads vertex x/y/z (any scalar type), normals (nx/ny/nz or normal_x/...), intensity
// (intensity, scalar_intensity) and colour (red/green/blue, diffuse_*), and faces from a
// `vertex_indices`/`vertex_index` list (polygons are fan-triangulated). Other elements and
// properties are skipped. Declared counts are checked against the bytes present.
#pragma once

#include <string>
#include <string_view>

#include "engine/io/scan_data.h"

namespace symscan {

// Parses an in-memory PLY image. `name` is used in error messages only.
StatusOr<ScanData> ReadPly(std::string_view data, const std::string& name, const ReadOptions& options = {});

}  // namespace symscan
