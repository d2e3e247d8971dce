#include "client/sdk/symscan_client.h"

#include <openssl/evp.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>

#include "grpc/health/v1/health.grpc.pb.h"

namespace symscan::client {
namespace fs = std::filesystem;
namespace {

std::string Hex(const unsigned char* d, unsigned n) {
  static const char* k = "0123456789abcdef";
  std::string s;
  for (unsigned i = 0; i < n; ++i) {
    s += k[d[i] >> 4];
    s += k[d[i] & 15];
  }
  return s;
}

bool Retryable(const grpc::Status& s) {
  return s.error_code() == grpc::StatusCode::UNAVAILABLE || s.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED ||
         s.error_code() == grpc::StatusCode::ABORTED;
}

void Backoff(const ClientOptions& o, int attempt) {
  const int ms = std::min(5000, o.retry_backoff_ms << std::min(attempt, 10));
  std::this_thread::sleep_for(std::chrono::milliseconds(ms));
}

std::string RandomUploadId() {
  std::random_device rd;
  std::mt19937_64 rng((static_cast<std::uint64_t>(rd()) << 32) ^ rd());
  char buf[40];
  std::snprintf(buf, sizeof buf, "u-%016llx%08llx", static_cast<unsigned long long>(rng()),
                static_cast<unsigned long long>(rng() & 0xffffffffu));
  return buf;
}

}  // namespace

std::string IdempotentUploadId(const std::string& key, const std::string& sha256) {
  return "u-" + BytesSha256("symscan.upload/1\n" + key + "\n" + sha256).substr(0, 40);
}

absl::Status FromGrpc(const grpc::Status& s) {
  return absl::Status(static_cast<absl::StatusCode>(s.error_code()), s.error_message());
}

std::string BytesSha256(const std::string& data) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned n = 0;
  EVP_Digest(data.data(), data.size(), md, &n, EVP_sha256(), nullptr);
  return Hex(md, n);
}

absl::StatusOr<std::string> FileSha256(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError("cannot read " + path);
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr);
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (in.gcount() > 0) EVP_DigestUpdate(ctx.get(), buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) return absl::DataLossError("read error on " + path);
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned n = 0;
  EVP_DigestFinal_ex(ctx.get(), md, &n);
  return Hex(md, n);
}

Client::Client(ClientOptions options, std::shared_ptr<grpc::Channel> channel)
    : options_(std::move(options)), channel_(std::move(channel)), stub_(v1::Symscan::NewStub(channel_)) {}

absl::StatusOr<std::unique_ptr<Client>> Client::Connect(const ClientOptions& options) {
  if (options.server.find(':') == std::string::npos)
    return absl::InvalidArgumentError("--server '" + options.server + "' is not ADDR:PORT");
  if (options.chunk_bytes == 0 || options.chunk_bytes > (1u << 20))
    return absl::InvalidArgumentError("chunk_bytes must be in (0, 1 MiB]");
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(8 << 20);
  args.SetMaxSendMessageSize(8 << 20);
  // Keepalive within what the server permits (GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS = 10 s).
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 30000);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 10000);
  args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 0);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 2000);
  // Result chunks are up to 1 MiB: let a few be in flight per stream.
  args.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 8 << 20);
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (!options.tls_ca.empty() || !options.tls_cert.empty() || !options.tls_key.empty()) {
    if (options.tls_cert.empty() != options.tls_key.empty())
      return absl::InvalidArgumentError("--tls-cert and --tls-key go together: give both, or neither");
    const auto read = [](const std::string& flag, const std::string& path) -> absl::StatusOr<std::string> {
      if (path.empty()) return std::string();
      std::ifstream in(path, std::ios::binary);
      if (!in) return absl::NotFoundError(flag + ": cannot read " + path);
      std::ostringstream ss;
      ss << in.rdbuf();
      if (ss.str().find("-----BEGIN ") == std::string::npos) return absl::InvalidArgumentError(flag + ": " + path + " is not PEM");
      return ss.str();
    };
    grpc::SslCredentialsOptions o;
    auto ca = read("--tls-ca", options.tls_ca);
    auto cert = read("--tls-cert", options.tls_cert);
    auto key = read("--tls-key", options.tls_key);
    for (const auto* s : {&ca, &cert, &key})
      if (!s->ok()) return s->status();
    o.pem_root_certs = *ca;  // empty = the system's roots
    o.pem_cert_chain = *cert;
    o.pem_private_key = *key;
    credentials = grpc::SslCredentials(o);
  }
  auto channel = grpc::CreateCustomChannel(options.server, credentials, args);
  return std::unique_ptr<Client>(new Client(options, std::move(channel)));
}

void Client::Prepare(grpc::ClientContext& ctx, bool unary) const {
  if (!options_.token.empty()) ctx.AddMetadata("authorization", "Bearer " + options_.token);
  if (unary) ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(options_.rpc_timeout_ms));
  // Wait for a (re)connecting server instead of failing at once.
  ctx.set_wait_for_ready(true);
  if (!unary) ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::hours(24 * 365));
}

std::unique_ptr<grpc::ClientWriter<v1::UploadScanRequest>> Client::OpenUpload(grpc::ClientContext& ctx,
                                                                            v1::UploadScanResponse& response,
                                                                            const std::string& upload_id,
                                                                            const std::string& file_name,
                                                                            std::uint64_t total_size, bool& ok) const {
  Prepare(ctx, false);
  auto w = stub_->UploadScan(&ctx, &response);
  v1::UploadScanRequest req;
  req.mutable_start()->set_upload_id(upload_id);
  req.mutable_start()->set_file_name(file_name);
  req.mutable_start()->set_total_size(total_size);
  ok = w->Write(req);
  return w;
}

absl::StatusOr<v1::UploadScanResponse> Client::UploadBytes(const std::string& upload_id, const std::string& file_name,
                                                           const std::string& data, std::uint64_t max_bytes,
                                                           const std::string& sha256) {
  std::uint64_t committed = 0;
  {
    auto q = QueryUpload(upload_id);
    if (q.ok()) committed = q->committed_offset();
    else if (q.status().code() != absl::StatusCode::kNotFound) return q.status();
  }
  grpc::ClientContext ctx;
  v1::UploadScanResponse resp;
  bool ok = false;
  auto w = OpenUpload(ctx, resp, upload_id, file_name, data.size(), ok);
  std::uint64_t sent = 0;
  for (std::uint64_t off = committed; ok && off < data.size() && sent < max_bytes;) {
    const std::uint64_t n = std::min<std::uint64_t>({options_.chunk_bytes, data.size() - off, max_bytes - sent});
    v1::UploadScanRequest c;
    c.mutable_chunk()->set_offset(off);
    c.mutable_chunk()->set_data(data.substr(off, n));
    ok = w->Write(c);
    off += n;
    sent += n;
  }
  if (ok && committed + sent >= data.size()) {
    v1::UploadScanRequest f;
    f.mutable_finish()->set_sha256(sha256);
    w->Write(f);
  }
  w->WritesDone();
  const grpc::Status s = w->Finish();
  if (!s.ok()) return FromGrpc(s);
  return resp;
}

absl::StatusOr<v1::UploadScanResponse> Client::Upload(const std::string& path,
                                                      const std::function<void(std::uint64_t, std::uint64_t)>& on_progress,
                                                      std::string upload_id, std::string sha256) {
  std::error_code ec;
  const std::uint64_t size = fs::file_size(path, ec);
  if (ec) return absl::NotFoundError("cannot read " + path + ": " + ec.message());
  absl::StatusOr<std::string> sha = sha256.empty() ? FileSha256(path) : absl::StatusOr<std::string>(sha256);
  if (!sha.ok()) return sha.status();
  const bool chosen_id = !upload_id.empty();
  if (!chosen_id) upload_id = RandomUploadId();
  const std::string name = fs::path(path).filename().string();
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError("cannot read " + path);
  grpc::Status last;
  for (int attempt = 0; attempt <= options_.max_retries; ++attempt) {
    if (attempt > 0) Backoff(options_, attempt - 1);
    std::uint64_t committed = 0;
    if (attempt > 0 || chosen_id) {
      auto q = QueryUpload(upload_id);
      if (q.ok()) {
        if (q->complete() && q->sha256() != *sha)
          return absl::FailedPreconditionError("upload " + upload_id + " already holds other content (sha256 " + q->sha256() +
                                               ", this file's is " + *sha + ")");
        if (q->complete()) {
          if (on_progress) on_progress(size, size);
          last = grpc::Status::OK;  // an earlier attempt's error is moot: the upload is there
          break;
        }
        committed = q->committed_offset();
      } else if (q.status().code() != absl::StatusCode::kNotFound) {
        last = grpc::Status(static_cast<grpc::StatusCode>(q.status().code()), std::string(q.status().message()));
        if (!Retryable(last)) return q.status();
        continue;
      }
    }
    grpc::ClientContext ctx;
    v1::UploadScanResponse resp;
    bool ok = false;
    auto w = OpenUpload(ctx, resp, upload_id, name, size, ok);
    in.clear();
    in.seekg(static_cast<std::streamoff>(committed));
    // One message reused for every chunk: the file is read straight into its buffer.
    v1::UploadScanRequest c;
    std::string& buf = *c.mutable_chunk()->mutable_data();
    for (std::uint64_t off = committed; ok && off < size;) {
      const std::uint64_t n = std::min<std::uint64_t>(options_.chunk_bytes, size - off);
      buf.resize(n);
      in.read(buf.data(), static_cast<std::streamsize>(n));
      if (static_cast<std::uint64_t>(in.gcount()) != n) return absl::DataLossError(path + " changed while uploading");
      c.mutable_chunk()->set_offset(off);
      ok = w->Write(c);
      off += n;
      if (ok && on_progress) on_progress(off, size);
    }
    if (ok) {
      v1::UploadScanRequest f;
      f.mutable_finish()->set_sha256(*sha);
      w->Write(f);
    }
    w->WritesDone();
    last = w->Finish();
    if (last.ok() && !resp.sha256().empty()) return resp;
    if (!last.ok() && !Retryable(last)) return FromGrpc(last);
  }
  if (last.ok()) {
    // A retry found the upload already complete (its earlier response was lost).
    v1::UploadScanResponse r;
    r.set_upload_id(upload_id);
    r.set_committed_size(size);
    r.set_sha256(*sha);
    return r;
  }
  return FromGrpc(last);
}

// One unary call with the client's deadline and token.
template <typename Response, typename Request, typename Method>
absl::StatusOr<Response> Client::Unary(Method method, const Request& request) const {
  grpc::ClientContext ctx;
  Prepare(ctx, true);
  Response response;
  if (grpc::Status s = (stub_.get()->*method)(&ctx, request, &response); !s.ok()) return FromGrpc(s);
  return response;
}

absl::StatusOr<v1::QueryUploadResponse> Client::QueryUpload(const std::string& upload_id) {
  v1::QueryUploadRequest req;
  req.set_upload_id(upload_id);
  return Unary<v1::QueryUploadResponse>(&v1::Symscan::Stub::QueryUpload, req);
}

absl::StatusOr<v1::Job> Client::Submit(const v1::SubmitJobRequest& request) {
  return Unary<v1::Job>(&v1::Symscan::Stub::SubmitJob, request);
}

absl::StatusOr<v1::Job> Client::GetJob(const std::string& id) {
  v1::GetJobRequest req;
  req.set_id(id);
  return Unary<v1::Job>(&v1::Symscan::Stub::GetJob, req);
}

absl::StatusOr<v1::ListJobsResponse> Client::ListJobs(v1::JobState state, int page_size, const std::string& page_token) {
  v1::ListJobsRequest req;
  req.set_state(state);
  req.set_page_size(page_size);
  req.set_page_token(page_token);
  return Unary<v1::ListJobsResponse>(&v1::Symscan::Stub::ListJobs, req);
}

absl::StatusOr<v1::Job> Client::Cancel(const std::string& id) {
  v1::CancelJobRequest req;
  req.set_id(id);
  return Unary<v1::Job>(&v1::Symscan::Stub::CancelJob, req);
}

absl::Status Client::Delete(const std::string& id) {
  v1::DeleteJobRequest req;
  req.set_id(id);
  return Unary<v1::DeleteJobResponse>(&v1::Symscan::Stub::DeleteJob, req).status();
}

absl::StatusOr<v1::Job> Client::Watch(const std::string& id, const std::function<void(const v1::JobEvent&)>& on_event) {
  grpc::Status last;
  for (int attempt = 0; attempt <= options_.max_retries; ++attempt) {
    if (attempt > 0) Backoff(options_, attempt - 1);
    grpc::ClientContext ctx;
    Prepare(ctx, false);
    v1::WatchJobRequest req;
    req.set_id(id);
    auto r = stub_->WatchJob(&ctx, req);
    v1::JobEvent e;
    bool finished = false;
    while (r->Read(&e)) {
      if (on_event) on_event(e);
      if (e.has_finished()) finished = true;
    }
    last = r->Finish();
    if (finished) return GetJob(id);
    if (last.ok()) continue;  // the server closed the stream without an end state: reattach
    if (!Retryable(last) && last.error_code() != grpc::StatusCode::CANCELLED) return FromGrpc(last);
  }
  return FromGrpc(last);
}

absl::StatusOr<std::uint64_t> Client::StreamResults(const std::string& id, v1::ResultView view, std::uint64_t start_index,
                                                    const std::function<bool(const v1::ResultChunk&)>& on_chunk) {
  grpc::ClientContext ctx;
  Prepare(ctx, false);
  v1::StreamResultsRequest req;
  req.set_id(id);
  req.set_view(view);
  req.set_start_index(start_index);
  auto r = stub_->StreamResults(&ctx, req);
  v1::ResultChunk c;
  std::uint64_t next = start_index;
  while (r->Read(&c)) {
    if (c.index() != next) {
      ctx.TryCancel();
      r->Finish();
      return absl::DataLossError("StreamResults: chunk " + std::to_string(c.index()) + " arrived, expected " + std::to_string(next));
    }
    const bool more = on_chunk(c);
    ++next;
    if (!more) {
      ctx.TryCancel();
      r->Finish();
      return next;
    }
  }
  if (grpc::Status s = r->Finish(); !s.ok()) return FromGrpc(s);
  return next;
}

absl::StatusOr<v1::Manifest> Client::FetchResults(const std::string& id, const std::string& dir, const FetchOptions& options) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return absl::InvalidArgumentError("--out: cannot create " + dir + ": " + ec.message());
  // Progress of an interrupted fetch: the job id and the next chunk index; the files so far
  // are NAME.part, written at their offsets.
  const std::string state_path = dir + "/.symscan-results.partial";
  const std::string manifest_path = dir + "/.symscan-results.manifest";
  std::uint64_t next = 0;
  v1::Manifest manifest;
  {
    std::ifstream st(state_path);
    std::string job;
    std::uint64_t n = 0;
    if (st >> job >> n && job == id) {
      std::ifstream mf(manifest_path, std::ios::binary);
      std::ostringstream ss;
      ss << mf.rdbuf();
      if (manifest.ParseFromString(ss.str()) && manifest.total_chunks() > 0) next = n;
    }
  }
  std::uint64_t received = 0;
  absl::Status failure;
  auto on_chunk = [&](const v1::ResultChunk& c) -> bool {
    if (c.has_manifest()) {
      manifest = c.manifest();
      std::ofstream mf(manifest_path, std::ios::binary | std::ios::trunc);
      mf << manifest.SerializeAsString();
      for (const auto& f : manifest.files()) {
        std::ofstream create(dir + "/" + f.name() + ".part", std::ios::binary | std::ios::trunc);
      }
    } else if (c.has_file()) {
      const v1::FileChunk& f = c.file();
      if (f.name().find('/') != std::string::npos || f.name().empty()) {
        failure = absl::DataLossError("StreamResults sent a bad file name '" + f.name() + "'");
        return false;
      }
      std::fstream out(dir + "/" + f.name() + ".part", std::ios::binary | std::ios::in | std::ios::out);
      if (!out) {
        failure = absl::InternalError("cannot write " + dir + "/" + f.name() + ".part");
        return false;
      }
      out.seekp(static_cast<std::streamoff>(f.offset()));
      out.write(f.data().data(), static_cast<std::streamsize>(f.data().size()));
      if (!out) {
        failure = absl::ResourceExhaustedError("write failed on " + dir + "/" + f.name() + ".part");
        return false;
      }
    }
    {
      std::ofstream st(state_path, std::ios::trunc);
      st << id << " " << c.index() + 1 << "\n";
    }
    ++received;
    return options.max_chunks == 0 || received < options.max_chunks;
  };
  grpc::Status last;
  for (int attempt = 0; attempt <= options_.max_retries; ++attempt) {
    if (attempt > 0) Backoff(options_, attempt - 1);
    auto r = StreamResults(id, v1::RESULT_VIEW_FILES, next, on_chunk);
    if (!failure.ok()) return failure;
    if (r.ok()) {
      next = *r;
      if (manifest.total_chunks() > 0 && next >= manifest.total_chunks()) break;
      if (options.max_chunks != 0 && received >= options.max_chunks)
        return absl::CancelledError("FetchResults stopped after " + std::to_string(received) + " chunks (resumable)");
      continue;
    }
    const auto code = r.status().code();
    if (code != absl::StatusCode::kUnavailable && code != absl::StatusCode::kDeadlineExceeded &&
        code != absl::StatusCode::kAborted && code != absl::StatusCode::kCancelled)
      return r.status();
    // Resume after the last chunk we stored.
    std::ifstream st(state_path);
    std::string job;
    if (!(st >> job >> next)) next = 0;
  }
  if (manifest.total_chunks() == 0 || next < manifest.total_chunks())
    return absl::UnavailableError("FetchResults: the result stream kept breaking; run again to resume");
  for (const auto& f : manifest.files()) {
    const std::string part = dir + "/" + f.name() + ".part";
    const std::uint64_t size = fs::file_size(part, ec);
    if (ec || size != f.size())
      return absl::DataLossError(f.name() + ": received " + std::to_string(size) + " bytes, expected " + std::to_string(f.size()));
    auto sha = FileSha256(part);
    if (!sha.ok()) return sha.status();
    if (*sha != f.sha256()) return absl::DataLossError(f.name() + ": sha256 mismatch after download");
    fs::rename(part, dir + "/" + f.name(), ec);
    if (ec) return absl::InternalError("cannot rename " + part + ": " + ec.message());
  }
  fs::remove(state_path, ec);
  fs::remove(manifest_path, ec);
  return manifest;
}

absl::StatusOr<std::string> Client::Health(const std::string& service) {
  auto stub = grpc::health::v1::Health::NewStub(channel_);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(options_.rpc_timeout_ms));
  grpc::health::v1::HealthCheckRequest req;
  req.set_service(service);
  grpc::health::v1::HealthCheckResponse resp;
  if (grpc::Status s = stub->Check(&ctx, req, &resp); !s.ok()) return FromGrpc(s);
  return grpc::health::v1::HealthCheckResponse::ServingStatus_Name(resp.status());
}

}  // namespace symscan::client
