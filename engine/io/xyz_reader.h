// ReadXyz: whitespace- or comma-separated text point clouds (.xyz, .txt, .pts, .asc).
// Columns per line: 3 = x y z; 4 = x y z intensity; 6 = x y z nx ny nz (.xyz) or
// x y z r g b (.pts convention when `pts_layout`); 7 = x y z intensity r g b (Leica PTS).
// A first line holding a single integer (PTS point count) is skipped. Lines starting with
// '#' or '//' are comments. Every data line must have the same column count.
#pragma once

#include <string>
#include <string_view>

#include "engine/io/scan_data.h"

namespace symscan {

// `pts_layout`: interpret 6 columns as x y z r g b (true, .pts) or x y z nx ny nz (false).
StatusOr<ScanData> ReadXyz(std::string_view data, const std::string& name, bool pts_layout,
                           const ReadOptions& options = {});

}  // namespace symscan
