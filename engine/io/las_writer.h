// WriteLasWithLabels: a LAS 1.4 copy of a LAS file with per-point integer labels appended as
// Extra Bytes (ASPRS LAS 1.4 R15, section 2.6 and the Extra Bytes VLR, user "LASF_Spec",
// record 4). The header (scale, offset, bounds, system and software, global encoding), every
// VLR (CRS records included) and every point record are kept byte for byte; the version
// becomes 1.4, the header 375 bytes, and each record grows by 4 bytes per label. Point formats
// 0-10 are all valid in LAS 1.4, so none is changed. Extra bytes the file already has are kept,
// and their descriptors go first in the merged Extra Bytes record (described as undocumented
// extra bytes when the file has none). Waveform data and EVLRs after the points are copied, their
// offsets moved.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/status.h"

namespace symscan {

struct LasLabel {
  std::string name;                 // at most 32 characters, e.g. "symmetry"
  std::string description;          // at most 32 characters
  std::vector<std::int32_t> values;  // one per point record of the source, in file order
  std::int32_t no_data = -1;        // recorded as the field's no_data value
};

// `source` is a whole uncompressed LAS 1.0-1.4 file. INVALID_ARGUMENT when it is not one (or is
// inconsistent or truncated), or when a label has the wrong number of values or a bad name;
// INTERNAL on an I/O error.
Status WriteLasWithLabels(const std::string& path, std::string_view source, const std::vector<LasLabel>& labels);

}  // namespace symscan
