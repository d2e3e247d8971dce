// symscan::client::Client: the C++ SDK of the symscan service, used by the CLI and every
// integration test. Depends on proto/ only (never on the engine). Synchronous: each call
// blocks the calling thread; one Client may be used from several threads.
//
//   auto c = Client::Connect({.server = "127.0.0.1:50051"});
//   auto up = (*c)->Upload("scan.ply");                     // resumable, sha256-verified
//   v1::SubmitJobRequest r; r.set_upload_id(up->upload_id());
//   auto job = (*c)->Submit(r);
//   (*c)->Watch(job->id(), [](const v1::JobEvent& e) { ... });  // until it finishes
//   (*c)->FetchResults(job->id(), "out/");                   // = `symscan detect --out out/`
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <absl/status/status.h>
#include <absl/status/statusor.h>
#include <grpcpp/channel.h>

#include "symscan/v1/symscan.grpc.pb.h"

namespace symscan::client {

struct ClientOptions {
  std::string server = "127.0.0.1:50051";  // ADDR:PORT (--server, SYMSCAN_SERVER)
  std::string token = "";                  // bearer token (--token, SYMSCAN_TOKEN); empty = none
  // TLS: the CA that signed the server's certificate (--tls-ca, SYMSCAN_TLS_CA); empty with no
  // client certificate = plaintext. A client certificate and key (--tls-cert, --tls-key,
  // SYMSCAN_TLS_CERT, SYMSCAN_TLS_KEY) for servers that require one (mTLS). PEM file paths.
  std::string tls_ca = "";
  std::string tls_cert = "";
  std::string tls_key = "";
  int rpc_timeout_ms = 30000;              // deadline of unary calls
  int max_retries = 8;                     // reconnects of uploads, watches and result streams
  int retry_backoff_ms = 200;              // first backoff, doubled per retry up to 5 s
  std::size_t chunk_bytes = 1 << 20;       // upload chunk size; (0, 1 MiB]
};

struct FetchOptions {
  // Stop (returning CANCELLED) after this many chunks of this call; 0 = no limit. A later
  // FetchResults into the same directory resumes where this one stopped.
  std::uint64_t max_chunks = 0;
};

class Client {
 public:
  static absl::StatusOr<std::unique_ptr<Client>> Connect(const ClientOptions& options);

  // Uploads a file with retry and resume; returns the completed upload. `on_progress`
  // receives (committed bytes, total bytes). `upload_id` empty = a fresh random id; a given id
  // that the server already holds complete with the same sha256 is returned without sending
  // a byte (and one it holds in part is resumed). `sha256`: the file's, when the caller has it.
  absl::StatusOr<v1::UploadScanResponse> Upload(const std::string& path,
                                                const std::function<void(std::uint64_t, std::uint64_t)>& on_progress = {},
                                                std::string upload_id = "", std::string sha256 = "");
  // One UploadScan stream over bytes in memory, sending at most `max_bytes` of them from
  // the committed offset (tests use this to break an upload part-way). No retries.
  absl::StatusOr<v1::UploadScanResponse> UploadBytes(const std::string& upload_id, const std::string& file_name,
                                                     const std::string& data, std::uint64_t max_bytes,
                                                     const std::string& sha256);
  absl::StatusOr<v1::QueryUploadResponse> QueryUpload(const std::string& upload_id);
  absl::StatusOr<v1::Job> Submit(const v1::SubmitJobRequest& request);
  absl::StatusOr<v1::Job> GetJob(const std::string& id);
  absl::StatusOr<v1::ListJobsResponse> ListJobs(v1::JobState state, int page_size, const std::string& page_token);
  absl::StatusOr<v1::Job> Cancel(const std::string& id);
  absl::Status Delete(const std::string& id);
  // Follows the job until it finishes, reconnecting when the stream breaks; returns the
  // final job. `on_event` runs on the calling thread.
  absl::StatusOr<v1::Job> Watch(const std::string& id, const std::function<void(const v1::JobEvent&)>& on_event = {});
  // One StreamResults call from `start_index`; `on_chunk` returning false stops the stream
  // (the call is cancelled, as when a client vanishes). Returns the next index to ask for.
  absl::StatusOr<std::uint64_t> StreamResults(const std::string& id, v1::ResultView view, std::uint64_t start_index,
                                              const std::function<bool(const v1::ResultChunk&)>& on_chunk);
  // Writes the job's output directory into `dir` (the files `symscan detect --out dir`
  // writes), verifying each file's size and sha256. Resumes an earlier interrupted fetch
  // into the same directory; retries broken streams.
  absl::StatusOr<v1::Manifest> FetchResults(const std::string& id, const std::string& dir, const FetchOptions& options = {});
  // grpc.health.v1 status of `service` ("" = the whole server): "SERVING", "NOT_SERVING", ...
  absl::StatusOr<std::string> Health(const std::string& service = "");

  const ClientOptions& options() const { return options_; }

 private:
  explicit Client(ClientOptions options, std::shared_ptr<grpc::Channel> channel);
  void Prepare(grpc::ClientContext& ctx, bool unary) const;
  template <typename Response, typename Request, typename Method>
  absl::StatusOr<Response> Unary(Method method, const Request& request) const;
  // Opens an UploadScan stream and sends its start message; `ok` = the write went through.
  std::unique_ptr<grpc::ClientWriter<v1::UploadScanRequest>> OpenUpload(grpc::ClientContext& ctx,
                                                                      v1::UploadScanResponse& response,
                                                                      const std::string& upload_id,
                                                                      const std::string& file_name,
                                                                      std::uint64_t total_size, bool& ok) const;

  const ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Symscan::Stub> stub_;
};

// grpc::Status -> absl::Status (same code and message).
absl::Status FromGrpc(const grpc::Status& status);
// The upload id a submit with idempotency key `key` uses for content `sha256`: a retried
// submit of the same file finds its bytes on the server under it and does not send them again.
std::string IdempotentUploadId(const std::string& key, const std::string& sha256);
// Lower-case hex sha256 of a file or of bytes.
absl::StatusOr<std::string> FileSha256(const std::string& path);
std::string BytesSha256(const std::string& data);

}  // namespace symscan::client
