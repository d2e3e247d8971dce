// S3ObjectStore: ObjectStore on S3-compatible object storage (AWS S3, MinIO, Ceph RGW, ...)
// through libcurl, with requests signed by AWS Signature Version 4 (CURLOPT_AWS_SIGV4) and
// path-style addressing (ENDPOINT/BUCKET/KEY), which every S3-compatible server accepts.
//
// PutFile sends files up to `part_bytes` in one PUT and larger ones as a multipart upload of
// `part_bytes` parts (aborted if any part fails); the object's sha256 travels as the metadata
// x-amz-meta-sha256 and every request carries x-amz-content-sha256 of its payload. GetFile
// recomputes the sha256 of what it received and refuses a mismatch (DATA_LOSS).
//
// Thread-safe: every request uses its own curl handle.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "server/objects/object_store.h"

namespace symscan::server {

struct S3Options {
  std::string bucket;
  std::string prefix;             // keys are PREFIX/KEY; empty = the bucket's root
  std::string endpoint;           // http(s)://HOST[:PORT]; empty = https://s3.REGION.amazonaws.com
  std::string region = "us-east-1";
  std::string access_key_id;
  std::string secret_access_key;
  std::uint64_t part_bytes = 16ull << 20;  // multipart part size; [5 MiB, 5 GiB]
  int connect_timeout_s = 10;
  int timeout_s = 120;            // a transfer slower than 1 KB/s for this long is ended; no cap on a whole one
  Status Validate() const;
};

// s3://BUCKET[/PREFIX] -> bucket and prefix of `options`. INVALID_ARGUMENT naming the value.
Status ParseS3Url(const std::string& url, S3Options& options);

class S3ObjectStore final : public ObjectStore {
 public:
  static StatusOr<std::unique_ptr<S3ObjectStore>> Open(const S3Options& options);

  Status PutFile(const std::string& key, const std::string& path, const std::string& sha256) override;
  Status GetFile(const std::string& key, const std::string& path) override;
  StatusOr<ObjectInfo> Head(const std::string& key) override;
  StatusOr<std::vector<std::string>> List(const std::string& prefix) override;
  Status DeletePrefix(const std::string& prefix) override;
  std::string Describe() const override;

  // Creates the bucket (tests and first-time setup); an existing bucket of ours is not an error.
  Status CreateBucket();

 private:
  explicit S3ObjectStore(S3Options options) : o_(std::move(options)) {}
  struct Response;
  struct Request;
  StatusOr<Response> Send(const Request& request) const;
  std::string ObjectPath(const std::string& key) const;  // /BUCKET/PREFIX/KEY, escaped
  const S3Options o_;
};

}  // namespace symscan::server
