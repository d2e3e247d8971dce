// ResultPlan: the chunk sequence StreamResults sends for one finished job and view
// (symscan.proto ResultView). The sequence is a pure function of the stored result, so a
// client that lost its connection asks for `start_index` and gets exactly the chunks it
// missed. Chunks are produced on demand from the job's result directory; the decoded
// urshape and label files are kept for the plan's lifetime.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/status.h"
#include "engine/io/scan_data.h"
#include "symscan/v1/stored_result.pb.h"

namespace symscan::server {

class ResultPlan {
 public:
  static constexpr std::size_t kFileChunkBytes = 1 << 20;
  static constexpr std::size_t kUrshapeChunkPoints = 32768;  // 768 KiB of positions + normals
  static constexpr std::size_t kLabelChunkPoints = 40000;    // 800 KiB

  // `result_dir` holds stored_result.pb and out/ (JobRunner).
  static StatusOr<ResultPlan> Load(const std::string& result_dir, v1::ResultView view);

  std::uint64_t size() const { return entries_.size(); }
  // Chunk `index` < size(); DATA_LOSS if the stored files changed under us.
  StatusOr<v1::ResultChunk> Chunk(std::uint64_t index);

 private:
  enum class Kind { kManifest, kFile, kUrshape, kInstances, kLabels, kRelations };
  struct Entry {
    Kind kind;
    std::uint32_t item = 0;     // file or symmetry index
    std::uint64_t first = 0;    // byte offset or first point
    std::uint64_t count = 0;    // bytes or points
  };
  StatusOr<const ScanData*> Cached(const std::string& file, bool labels);

  std::string dir_;
  v1::StoredResult stored_;
  std::vector<Entry> entries_;
  std::string cached_name_;
  std::optional<ScanData> cached_;
};

}  // namespace symscan::server
