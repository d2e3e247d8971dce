// UploadFiles: the bytes of resumable uploads (google.bytestream pattern). The committed
// size of an upload lives in the JobStore and only moves after the bytes are fsynced, so after a crash or a broken connection the client resumes at the committed
// offset (QueryUpload) and nothing acknowledged is lost.
//
// Thread-safety: calls for different uploads may run concurrently; one upload is driven by
// one stream at a time (a second stream on the same upload gets FAILED_PRECONDITION).
#pragma once

#include <cstdint>
#include <mutex>
#include <set>
#include <string>
#include <string_view>

#include "server/store/job_store.h"

namespace symscan::server {

class UploadFiles {
 public:
  UploadFiles(std::string dir, JobStore& store, std::uint64_t max_size) : dir_(std::move(dir)), store_(store), max_size_(max_size) {}

  // A new upload with the client's `id` (empty: one is generated). INVALID_ARGUMENT for a bad
  // id or a file name with a path or without an extension; RESOURCE_EXHAUSTED above the
  // size limit.
  StatusOr<UploadRecord> Start(const std::string& id, const std::string& file_name, std::uint64_t total_size,
                               std::int64_t now_ms);
  // Re-opens an incomplete upload at its committed offset (bytes past it are discarded) and
  // marks it busy until Release().
  StatusOr<UploadRecord> Resume(const std::string& id);
  void Release(const std::string& id);
  // Appends at `offset`, which must equal the committed size; fsyncs, then commits.
  // RESOURCE_EXHAUSTED when the data would pass the declared size or the server limit.
  Status Append(UploadRecord& upload, std::uint64_t offset, std::string_view data);
  // Verifies the whole file against `sha256` (lower-case hex) and marks the upload complete.
  // A mismatch is INVALID_ARGUMENT and resets the upload to empty.
  Status Finish(UploadRecord& upload, const std::string& sha256);

  // DIR/<id>.<extension of the file name>: the extension selects the reader (.xyz and .csv
  // have no magic bytes).
  std::string DataPath(const UploadRecord& upload) const;
  std::uint64_t max_size() const { return max_size_; }

 private:
  bool Acquire(const std::string& id);

  const std::string dir_;
  JobStore& store_;
  const std::uint64_t max_size_;
  std::mutex mu_;
  std::set<std::string> busy_;  // guarded by mu_: uploads with a stream attached
};

}  // namespace symscan::server
