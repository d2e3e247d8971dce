// UploadFiles: the bytes of resumable uploads (google.bytestream pattern). Each upload is one
// file DIR/<id>.<ext>; its committed size lives in the JobStore and only moves after the bytes
// below it are fsynced, so after a crash or a broken connection the client resumes at the
// committed offset (QueryUpload) and nothing acknowledged is lost. To keep fsyncs off the
// per-chunk path, a session syncs and commits every `sync_bytes` and when it ends.
//
// Thread-safety: sessions of different uploads may run concurrently; an upload has at most
// one session at a time (a second gets ABORTED). A session is used by one thread
// at a time.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <map>
#include <set>
#include <string>
#include <string_view>

#include "server/objects/object_store.h"
#include "server/store/job_store.h"
#include "server/uploads/sha256.h"

namespace symscan::server {

class UploadFiles;

class UploadSession {
 public:
  ~UploadSession();  // syncs and commits what was written (best effort), releases the upload
  const UploadRecord& record() const { return record_; }
  // Bytes written by this session, fsynced or not.
  std::uint64_t written() const { return written_; }
  // Appends at `offset`, which must equal written(). RESOURCE_EXHAUSTED when the data would
  // pass the declared size or the server limit.
  Status Append(std::uint64_t offset, std::string_view data);
  // fdatasync, then moves the committed offset to written().
  Status Sync();
  // Syncs, checks the whole file against `sha256` (lower-case hex) and marks the upload
  // complete. A mismatch is INVALID_ARGUMENT and resets the upload to empty.
  Status Finish(const std::string& sha256);

 private:
  friend class UploadFiles;
  UploadSession(UploadFiles& files, UploadRecord record, int fd) : files_(files), record_(std::move(record)), fd_(fd) {}
  UploadFiles& files_;
  UploadRecord record_;
  int fd_;
  std::uint64_t written_ = 0;
  Sha256Hasher hash_;
};

class UploadFiles {
 public:
  // With `objects` (object storage shared by the replicas), a finished upload is put there
  // before it is marked complete, and EnsureLocal fetches it on other replicas.
  UploadFiles(std::string dir, JobStore& store, std::uint64_t max_size, std::uint64_t sync_bytes = 8 << 20,
              ObjectStore* objects = nullptr)
      : dir_(std::move(dir)), store_(store), max_size_(max_size), sync_bytes_(sync_bytes), objects_(objects) {}

  // A new upload with the client's `id` (empty: one is generated). INVALID_ARGUMENT for a bad
  // id or a file name with a path or without an extension; RESOURCE_EXHAUSTED above the
  // size limit.
  StatusOr<std::unique_ptr<UploadSession>> Start(const std::string& id, const std::string& file_name,
                                                 std::uint64_t total_size, std::int64_t now_ms);
  // Re-opens an incomplete upload at its committed offset (bytes past it are discarded). When
  // this replica does not hold the bytes below that offset (another replica received them and
  // the replicas share object storage, not a directory), the upload starts over here: its
  // committed offset goes back to 0 and the call is ABORTED, so the client asks QueryUpload
  // again and resends from 0.
  StatusOr<std::unique_ptr<UploadSession>> Resume(const std::string& id);
  // The complete upload's bytes in this replica's directory: DataPath, fetched from object
  // storage (and checked against the upload's sha256) when another replica received them. A
  // local copy is trusted only with its DataPath.sha256 marker (written once its bytes were
  // checked) naming the upload's sha256; concurrent calls for one upload fetch it once.
  StatusOr<std::string> EnsureLocal(const UploadRecord& upload);
  // The upload's key in object storage: uploads/<id>.<ext>.
  static std::string ObjectKey(const UploadRecord& upload);
  ObjectStore* objects() const { return objects_; }

  // DIR/<id>.<extension of the file name>: the extension selects the reader (.xyz and .csv
  // have no magic bytes).
  std::string DataPath(const UploadRecord& upload) const;
  std::uint64_t max_size() const { return max_size_; }

 private:
  friend class UploadSession;
  bool Acquire(const std::string& id);
  void Release(const std::string& id);

  const std::string dir_;
  JobStore& store_;
  const std::uint64_t max_size_;
  const std::uint64_t sync_bytes_;
  ObjectStore* const objects_;
  std::mutex fetch_mu_;  // guards fetching_
  std::map<std::string, std::shared_ptr<std::mutex>> fetching_;  // one fetch per upload at a time
  std::mutex mu_;
  std::set<std::string> busy_;  // guarded by mu_: uploads with a session
};

}  // namespace symscan::server
