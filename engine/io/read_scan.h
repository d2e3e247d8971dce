// ReadScan: opens a scan or mesh file and dispatches on its content and extension:
// .ply .pcd .las .xyz/.txt/.asc/.csv .pts .obj .off .stl. The file is memory-mapped, so
// peak memory is about the size of the decoded cloud.
#pragma once

#include <string>
#include <string_view>

#include "engine/io/scan_data.h"

namespace symscan {

StatusOr<ScanData> ReadScan(const std::string& path, const ReadOptions& options = {});

// The extensions ReadScan dispatches on, space-separated, and whether `name` ends in one
// (case-insensitive). A service checks this before it accepts bytes or a job.
inline constexpr const char* kScanExtensions = ".ply .pcd .las .xyz .txt .asc .csv .pts .obj .off .stl";
bool IsScanFileName(std::string_view name);

// Dispatches an in-memory image; `name` supplies the extension when the magic is ambiguous.
StatusOr<ScanData> ReadScanFromMemory(std::string_view data, const std::string& name, const ReadOptions& options = {});

}  // namespace symscan
