// ReadPcd: Point Cloud Library PCD v0.5/v0.7 files, DATA ascii, binary and binary_compressed
// (LZF, column-major). Reads x/y/z, normal_x/normal_y/normal_z, intensity and rgb/rgba.
// Organised clouds' NaN points follow ReadOptions::non_finite. A VIEWPOINT line sets the
// scanner position (PCL writes the sensor origin there).
#pragma once

#include <string>
#include <string_view>

#include "engine/io/scan_data.h"

namespace symscan {

StatusOr<ScanData> ReadPcd(std::string_view data, const std::string& name, const ReadOptions& options = {});

}  // namespace symscan
