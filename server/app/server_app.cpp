#include "server/app/server_app.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <grpcpp/security/server_credentials.h>

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/server_builder.h>
#include <spdlog/spdlog.h>

#include "server/logging/log_value.h"

#include "engine/io/atomic_file.h"
#include "server/objects/s3_object_store.h"
#include "server/store/postgres_job_store.h"
#include "server/store/sqlite_job_store.h"
#include "grpc/health/v1/health.pb.h"

namespace symscan::server {
namespace fs = std::filesystem;

namespace {

StatusOr<std::string> ReadPem(const std::string& setting, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return FailedPreconditionError(setting + ": cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (ss.str().find("-----BEGIN ") == std::string::npos) return InvalidArgumentError(setting + ": " + path + " is not PEM");
  return ss.str();
}

StatusOr<std::unique_ptr<JobStore>> OpenStore(const ServerConfig& config) {
  const std::string url = config.StoreUrl();
  if (url.rfind("sqlite:", 0) == 0) {
    SYMSCAN_ASSIGN_OR_RETURN(auto s, SqliteJobStore::Open(url.substr(7)));
    return std::unique_ptr<JobStore>(std::move(s));
  }
  PostgresStoreOptions o;
  o.url = url;
  o.pool_size = config.store_pool;
  SYMSCAN_ASSIGN_OR_RETURN(auto s, PostgresJobStore::Open(o));
  return std::unique_ptr<JobStore>(std::move(s));
}

StatusOr<std::unique_ptr<ObjectStore>> OpenObjects(const ServerConfig& config) {
  if (config.object_store.empty()) return std::unique_ptr<ObjectStore>();
  S3Options o;
  SYMSCAN_RETURN_IF_ERROR(ParseS3Url(config.object_store, o));
  o.endpoint = config.s3_endpoint;
  o.region = config.s3_region;
  const char* key = std::getenv("AWS_ACCESS_KEY_ID");
  const char* secret = std::getenv("AWS_SECRET_ACCESS_KEY");
  o.access_key_id = !config.s3_access_key_id.empty() ? config.s3_access_key_id : key ? key : "";
  o.secret_access_key = !config.s3_secret_access_key.empty() ? config.s3_secret_access_key : secret ? secret : "";
  o.part_bytes = static_cast<std::uint64_t>(config.s3_part_mib) << 20;
  SYMSCAN_ASSIGN_OR_RETURN(auto s, S3ObjectStore::Open(o));
  // Reachable and readable now, not at the first upload.
  if (auto probe = s->List("uploads/"); !probe.ok()) return probe.status();
  return std::unique_ptr<ObjectStore>(std::move(s));
}

std::string DefaultReplicaId(const ServerConfig& config) {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) std::snprintf(host, sizeof host, "localhost");
  // HOSTNAME:PORT names the replica across restarts (it recovers its own jobs at once); with
  // port 0 the port is not known yet, and the pid keeps replicas on one host apart.
  const std::string port = config.listen.substr(config.listen.rfind(':') + 1);
  return std::string(host) + ":" + (port == "0" ? "pid-" + std::to_string(::getpid()) : port);
}

// TLS (and mTLS with a client CA) from the config's PEM files, else plaintext.
StatusOr<std::shared_ptr<grpc::ServerCredentials>> Credentials(const ServerConfig& config) {
  if (config.tls_cert.empty()) return grpc::InsecureServerCredentials();
  grpc::SslServerCredentialsOptions o;
  SYMSCAN_ASSIGN_OR_RETURN(const std::string cert, ReadPem("tls-cert", config.tls_cert));
  SYMSCAN_ASSIGN_OR_RETURN(const std::string key, ReadPem("tls-key", config.tls_key));
  o.pem_key_cert_pairs.push_back({key, cert});
  if (!config.tls_client_ca.empty()) {
    SYMSCAN_ASSIGN_OR_RETURN(o.pem_root_certs, ReadPem("tls-client-ca", config.tls_client_ca));
    o.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(o);
}

}  // namespace

StatusOr<std::unique_ptr<ServerApp>> ServerApp::Start(const ServerConfig& config) {
  SYMSCAN_RETURN_IF_ERROR(config.Validate());
  std::unique_ptr<ServerApp> app(new ServerApp(config));
  std::error_code ec;
  for (const char* sub : {"", "/uploads", "/results"}) {
    fs::create_directories(config.data_dir + sub, ec);
    if (ec) return FailedPreconditionError("data-dir: cannot create " + config.data_dir + sub + ": " + ec.message());
  }
  SYMSCAN_ASSIGN_OR_RETURN(app->store_, OpenStore(config));
  if (auto* pg = dynamic_cast<PostgresJobStore*>(app->store_.get())) {
    // Leases compare wall clocks across replicas: refuse a clock far off the database's.
    SYMSCAN_ASSIGN_OR_RETURN(const std::int64_t skew, pg->ClockSkewMs(0, NowMs));
    const double lease_ms = config.lease_seconds * 1000;
    if (std::abs(static_cast<double>(skew)) > lease_ms / 3)
      return FailedPreconditionError("store: this host's clock is " + std::to_string(skew) +
                                     " ms off PostgreSQL's; leases need the replicas' clocks within lease-seconds / 3 (" +
                                     std::to_string(static_cast<std::int64_t>(lease_ms / 3)) + " ms): sync them with NTP");
    if (std::abs(skew) > 1000) spdlog::warn("event=clock_skew milliseconds={} reason=\"keep the replicas' clocks in sync (NTP)\"", skew);
  }
  const std::string replica = config.replica_id.empty() ? DefaultReplicaId(config) : config.replica_id;
  SYMSCAN_ASSIGN_OR_RETURN(RecoveredJobs recovered, app->store_->RecoverInterruptedJobs(replica, NowMs()));
  for (const std::string& id : recovered.requeued)
    spdlog::warn("job={} event=recovered reason=\"was running when its replica stopped\"", id);
  for (const std::string& id : recovered.cancelled)
    spdlog::warn("job={} event=cancelled reason=\"cancel requested, and its replica stopped\"", id);
  SYMSCAN_ASSIGN_OR_RETURN(app->objects_, OpenObjects(config));
  app->uploads_ = std::make_unique<UploadFiles>(config.data_dir + "/uploads", *app->store_, config.max_upload_bytes, 8 << 20,
                                                app->objects_.get());
  JobRunnerOptions ro;
  ro.data_dir = config.data_dir;
  ro.data_root = config.data_root;
  ro.workers = config.workers;
  ro.threads_per_job = config.threads_per_job;
  ro.max_points = config.max_points;
  ro.replica_id = replica;
  ro.lease_ms = static_cast<int>(config.lease_seconds * 1000);
  app->runner_ = std::make_unique<JobRunner>(*app->store_, app->events_, *app->uploads_, ro);
  app->pool_ = std::make_unique<ThreadPool>(config.handler_threads);
  ServiceOptions so;
  so.token = config.token;
  so.data_root = config.data_root;
  so.max_queued = config.queue_bound;
  so.per_job_threads = app->runner_->threads_per_job();
  so.max_points = config.max_points;
  app->service_ = std::make_unique<SymscanService>(so, *app->store_, app->events_, *app->uploads_, *app->runner_, *app->pool_);

  grpc::EnableDefaultHealthCheckService(true);
  // The default health service has no descriptor of its own: referencing the generated one
  // links it in and registers it, so reflection serves grpc.health.v1.Health (buf curl and
  // grpcurl then call it without a schema).
  (void)grpc::health::v1::HealthCheckRequest::descriptor();
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  SYMSCAN_ASSIGN_OR_RETURN(const std::shared_ptr<grpc::ServerCredentials> credentials, Credentials(config));
  grpc::ServerBuilder builder;
  builder.AddListeningPort(config.listen, credentials, &app->port_);
  builder.RegisterService(app->service_.get());
  builder.SetMaxReceiveMessageSize(8 << 20);
  builder.SetMaxSendMessageSize(8 << 20);
  // Long WatchJob / StreamResults streams: accept the client's keepalive pings. By default a gRPC
  // server treats pings more frequent than every 5 minutes without data as abuse and closes the
  // connection (GOAWAY "too_many_pings"); the SDK pings every 30 s.
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  // Uploads arrive in 1 MiB messages: let a few be in flight per stream.
  builder.AddChannelArgument(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 8 << 20);
  app->server_ = builder.BuildAndStart();
  if (!app->server_ || app->port_ == 0) return FailedPreconditionError("listen: cannot serve on " + config.listen);
  if (!config.health_listen.empty()) {
    // A second server with the default health service only: probes need no certificate or token.
    grpc::ServerBuilder hb;
    hb.AddListeningPort(config.health_listen, grpc::InsecureServerCredentials(), &app->health_port_);
    app->health_server_ = hb.BuildAndStart();
    if (!app->health_server_ || app->health_port_ == 0)
      return FailedPreconditionError("health-listen: cannot serve on " + config.health_listen);
  }
  app->SetServing(true);
  // Other replicas' submissions and cancels (PostgreSQL LISTEN/NOTIFY); polling otherwise.
  app->store_->Subscribe(StoreNotifications{[r = app->runner_.get()] { r->Notify(); },
                                            [r = app->runner_.get()](const std::string& id) { r->Cancel(id); }});
  app->runner_->Start();
  if (app->store_->shared()) app->watcher_ = std::make_unique<StoreWatcher>(*app->store_, app->events_, *app->runner_);
  app->janitor_ = std::thread([a = app.get()] { a->JanitorLoop(); });
  const std::string host = config.listen.substr(0, config.listen.rfind(':'));
  spdlog::info("event=serving listen={}:{} data_dir={} store={} objects={} replica={} workers={} threads_per_job={} auth={} tls={} health_listen={}", host,
               app->port_, config.data_dir, LogValue(RedactStoreUrl(config.StoreUrl())),
               LogValue(app->objects_ ? app->objects_->Describe() : "none"), LogValue(replica), config.workers, app->runner_->threads_per_job(),
               config.token.empty() ? "none" : "bearer",
               config.tls_cert.empty() ? "off" : (config.tls_client_ca.empty() ? "on" : "mtls"),
               app->health_server_ ? config.health_listen.substr(0, config.health_listen.rfind(':') + 1) + std::to_string(app->health_port_)
                                   : "none");
  if (!config.port_file.empty())
    SYMSCAN_RETURN_IF_ERROR(WriteFileAtomically(config.port_file, std::to_string(app->port_) + "\n", "symscan-server"));
  return app;
}

ServerApp::~ServerApp() { Shutdown(); }

void ServerApp::SetServing(bool serving) {
  for (grpc::Server* s : {server_.get(), health_server_.get()}) {
    if (!s) continue;
    auto* health = s->GetHealthCheckService();
    health->SetServingStatus(serving);
    health->SetServingStatus(v1::Symscan::service_full_name(), serving);
  }
}

void ServerApp::JanitorLoop() {
  std::unique_lock lock(mu_);
  while (!stopping_) {
    lock.unlock();
    const auto cutoff = NowMs() - static_cast<std::int64_t>(config_.retention_hours * 3600e3);
    auto expired = store_->ListFinishedBefore(cutoff);
    if (expired.ok()) {
      for (const std::string& id : *expired) {
        if (Status s = store_->DeleteJob(id); s.ok()) {
          runner_->RemoveResult(id);
          spdlog::info("job={} event=expired retention_hours={}", id, config_.retention_hours);
        }
      }
    } else {
      spdlog::error("event=retention_failed error={}", LogValue(expired.status().ToString()));
    }
    // Directories of attempts that lost their job or died mid-write (any replica's); every
    // tenth pass also this replica's copies of results whose job is gone.
    runner_->RemoveStaleAttempts(/*thorough=*/++janitor_passes_ % 10 == 0);
    RemoveOrphanUploadFiles();
    // Uploads expire too, unless a queued or running job still needs them.
    if (auto uploads = store_->ListUploadsBefore(cutoff); uploads.ok()) {
      for (const std::string& id : *uploads) {
        auto record = store_->GetUpload(id);
        if (!record.ok()) continue;
        auto deleted = store_->DeleteUploadIfUnused(id, cutoff);
        if (deleted.ok() && *deleted) {
          std::error_code ec;
          std::filesystem::remove(uploads_->DataPath(*record), ec);
          std::filesystem::remove(uploads_->DataPath(*record) + ".sha256", ec);
          if (objects_)
            if (Status s = objects_->DeletePrefix(UploadFiles::ObjectKey(*record)); !s.ok())
              spdlog::warn("upload={} event=expire_failed error={}", id, LogValue(s.ToString()));
          spdlog::info("upload={} event=expired retention_hours={}", id, config_.retention_hours);
        }
      }
    }
    lock.lock();
    // Check four times per retention period, at most once a second and at least once a minute.
    const auto period = std::chrono::milliseconds(
        std::clamp(static_cast<std::int64_t>(config_.retention_hours * 3600e3 / 4), std::int64_t{1000}, std::int64_t{60000}));
    cv_.wait_for(lock, period, [this] { return stopping_; });
  }
}

void ServerApp::RemoveOrphanUploadFiles() {
  // Another replica deleted the upload (retention) or this one fetched it from object storage:
  // its local files stay unless swept. Only files an hour old, so an upload being started (its
  // file exists before its record) is never taken.
  std::error_code ec;
  const auto cutoff = std::filesystem::file_time_type::clock::now() - std::chrono::hours(1);
  for (const auto& e : std::filesystem::directory_iterator(config_.data_dir + "/uploads", ec)) {
    if (!e.is_regular_file(ec) || e.last_write_time(ec) > cutoff) continue;
    const std::string name = e.path().filename().string();
    const std::string id = name.substr(0, name.find('.'));
    if (store_->GetUpload(id).status().code() == StatusCode::kNotFound) {
      std::filesystem::remove(e.path(), ec);
      spdlog::info("upload={} event=local_copy_removed file={}", LogValue(id), LogValue(name));
    }
  }
}

void ServerApp::Shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  spdlog::info("event=shutdown step=not_serving");
  if (service_) service_->BeginDrain();
  SetServing(false);
  if (store_) store_->Subscribe({});  // the runner goes before the store
  if (runner_) {
    runner_->StopClaiming();
    spdlog::info("event=shutdown step=drain running={} grace_seconds={}", runner_->running(), config_.grace_seconds);
    runner_->Drain(static_cast<int>(config_.grace_seconds * 1000));
  }
  watcher_.reset();  // after the drain: watchers of other replicas' jobs follow them until now
  if (service_) {
    spdlog::info("event=shutdown step=close_streams");
    service_->CloseStreams();
  }
  if (server_) {
    spdlog::info("event=shutdown step=stop_server");
    server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(5));
    server_->Wait();
  }
  if (health_server_) {
    health_server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
    health_server_->Wait();
  }
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (janitor_.joinable()) janitor_.join();
  pool_.reset();  // finishes posted handler work
  spdlog::info("event=shutdown step=done");
}

}  // namespace symscan::server
