// PointSink: shared by all readers. Applies the non-finite policy, picks the origin,
// converts double coordinates to float relative to it, and keeps attributes aligned.
// Internal to engine/io.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/io/scan_data.h"

namespace symscan::io_internal {

class PointSink {
 public:
  PointSink(const ReadOptions& options, std::string reader_name, std::string file_name);

  // Fixes the origin before the first point (LAS uses its header bounds).
  void SuggestOrigin(const Eigen::Vector3d& absolute_centre);
  void Reserve(std::size_t n, bool normals, bool intensity, bool colors);

  // Adds one record. Returns false and sets status() when the policy rejects it.
  // `record` is the 0-based record index, used in error messages.
  bool Add(std::size_t record, const Eigen::Vector3d& xyz, const Eigen::Vector3d* normal,
           const float* intensity, const std::array<std::uint8_t, 3>* color);
  // Dropped records map to -1; used by mesh readers to remap face indices.
  const std::vector<std::int64_t>& index_map() const { return index_map_; }
  void TrackIndexMap() { track_index_map_ = true; }

  const Status& status() const { return status_; }
  std::size_t kept() const { return cloud_.positions.size(); }
  std::size_t dropped() const { return dropped_; }
  PointCloud TakeCloud() { return std::move(cloud_); }
  // Per kept point, its record index; empty when no record was dropped (ScanData::source_index).
  std::vector<std::uint64_t> TakeSourceIndex() { return std::move(source_index_); }
  const Eigen::Vector3d& origin() const { return cloud_.origin; }
  bool origin_fixed() const { return origin_fixed_; }

 private:
  const ReadOptions& options_;
  std::string reader_name_;
  std::string file_name_;
  PointCloud cloud_;
  bool origin_fixed_ = false;
  std::size_t dropped_ = 0;
  bool track_index_map_ = false;
  std::vector<std::int64_t> index_map_;
  std::vector<std::uint64_t> source_index_;
  Status status_;
};

// Rejects declared counts beyond options and beyond what `available_bytes` could hold with
// at least `min_record_bytes` per record.
Status CheckDeclaredCount(const std::string& reader, const std::string& file, const char* what,
                          std::uint64_t declared, std::uint64_t limit, std::uint64_t available_bytes,
                          std::uint64_t min_record_bytes);

// Drops faces with out-of-range or dropped vertices (remapped through `index_map` when given).
// Returns INVALID_ARGUMENT for an out-of-range index.
Status RemapFaces(const std::string& reader, const std::string& file,
                  const std::vector<std::int64_t>* index_map, std::size_t vertex_count,
                  std::vector<std::array<std::uint32_t, 3>>& faces);

}  // namespace symscan::io_internal
