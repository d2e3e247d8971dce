// Checks on the names, ids and paths a request carries, before anything is stored, logged or
// opened: every one is refused with INVALID_ARGUMENT naming the field.
#pragma once

#include <string_view>

#include "engine/core/status.h"

namespace symscan::server {

// Job and upload ids: 1 to 64 characters of A-Z a-z 0-9 - _ ("../x" is not an id).
Status CheckId(std::string_view field, std::string_view id);

// Names, paths and keys: no control characters (bytes 0x00-0x1f and 0x7f, NUL included), so
// "scan.ply\0..." cannot run scan.ply and "a\nb.ply" cannot break a log line.
Status CheckText(std::string_view field, std::string_view value);

// A scan's file name must have an extension the readers know (ReadScan).
Status CheckScanExtension(std::string_view field, std::string_view name);

}  // namespace symscan::server
