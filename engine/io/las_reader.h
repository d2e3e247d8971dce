// ReadLas: ASPRS LAS 1.0-1.4, uncompressed, point data record formats 0-10.
// Coordinates are int32 * scale + offset, computed in double and stored relative to the
// origin (the header bounds' centre, see ReadOptions). Reads intensity and, for formats
// 2, 3, 5, 7, 8 and 10, RGB (16-bit values are scaled to 8 bits). LAZ-compressed files and
// unknown formats are refused with UNIMPLEMENTED naming the format.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "engine/io/scan_data.h"

namespace symscan {

StatusOr<ScanData> ReadLas(std::string_view data, const std::string& name, const ReadOptions& options = {});

// The fields of a point data record format 0-10 (ASPRS LAS 1.4 R15, table 7 onwards), in
// record order; empty for other formats.
std::vector<std::string> LasPointFields(int point_format);

}  // namespace symscan
