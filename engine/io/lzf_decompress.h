// LzfDecompress: the LZF format used by PCD's binary_compressed data (liblzf, Marc Lehmann).
#pragma once

#include <cstddef>
#include <string_view>
#include <vector>

#include "engine/core/status.h"

namespace symscan {

// Decompresses `in` into exactly `expected_size` bytes; DATA_LOSS on corrupt input.
StatusOr<std::vector<char>> LzfDecompress(std::string_view in, std::size_t expected_size);

}  // namespace symscan
