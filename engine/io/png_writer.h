// WritePng: 8-bit RGB PNG (zlib-compressed), for result renderings.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/core/status.h"

namespace symscan {

// `rgb` holds width*height*3 bytes, row-major from the top-left.
Status WritePng(const std::string& path, int width, int height, const std::vector<std::uint8_t>& rgb);

}  // namespace symscan
