// Mesh readers: Wavefront OBJ, OFF (Object File Format) and STL (ascii and binary).
// Polygons are fan-triangulated; STL vertices are welded by exact coordinate so the mesh
// has adjacency (needed for crease and border feature lines, thesis 5.2.1).
// The returned ScanData has both `mesh` and `cloud` (= the vertices).
#pragma once

#include <string>
#include <string_view>

#include "engine/io/scan_data.h"

namespace symscan {

StatusOr<ScanData> ReadObj(std::string_view data, const std::string& name, const ReadOptions& options = {});
StatusOr<ScanData> ReadOff(std::string_view data, const std::string& name, const ReadOptions& options = {});
StatusOr<ScanData> ReadStl(std::string_view data, const std::string& name, const ReadOptions& options = {});

}  // namespace symscan
