// ObjectStore: where uploads and results live when the replicas of a farm do not share a
// directory (S3-compatible object storage, S3ObjectStore). Each replica then keeps its
// --data-dir as a local cache: uploads are received there and put here when complete, a
// worker fetches a job's input from here, publishes its result here before the job is marked
// SUCCEEDED, and any replica fetches a result from here to stream it.
//
// Keys are relative to the store's prefix. Objects are written whole (a multipart upload for
// large ones) and carry the sha256 of their bytes, checked again when they are read back.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/status.h"

namespace symscan::server {

struct ObjectInfo {
  std::uint64_t size = 0;
  std::string sha256;  // lower-case hex, as written by PutFile; empty if the object has none
};

class ObjectStore {
 public:
  virtual ~ObjectStore() = default;
  // Writes the file at `path` as `key`, recording `sha256` (lower-case hex of its bytes).
  virtual Status PutFile(const std::string& key, const std::string& path, const std::string& sha256) = 0;
  // Reads `key` into `path` (written to path.part, then renamed). NOT_FOUND when absent;
  // DATA_LOSS when the bytes do not match the sha256 the object carries.
  virtual Status GetFile(const std::string& key, const std::string& path) = 0;
  // NOT_FOUND when absent.
  virtual StatusOr<ObjectInfo> Head(const std::string& key) = 0;
  // Keys under `prefix`, in order.
  virtual StatusOr<std::vector<std::string>> List(const std::string& prefix) = 0;
  // Deletes every object under `prefix` (none is not an error).
  virtual Status DeletePrefix(const std::string& prefix) = 0;
  // "s3://bucket/prefix at ENDPOINT", for logs (no credentials).
  virtual std::string Describe() const = 0;
};

}  // namespace symscan::server
