// ServerApp: symscan-server assembled: the job store (SQLite or PostgreSQL), uploads, the worker pool, the
// gRPC service with health checking and reflection, and the retention janitor.
//
// Start() recovers jobs that were running when the previous process died (they run again).
// Shutdown() is the SIGTERM sequence: health NOT_SERVING, stop claiming jobs, give running
// jobs `grace_seconds` to finish (the rest are stopped and requeued), then stop the gRPC
// server with a deadline, cancelling open streams.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>

#include <grpcpp/server.h>

#include "server/config/server_config.h"
#include "server/jobs/job_events.h"
#include "server/jobs/job_runner.h"
#include "server/jobs/store_watcher.h"
#include "server/service/symscan_service.h"
#include "server/service/thread_pool.h"
#include "server/objects/object_store.h"
#include "server/store/job_store.h"
#include "server/uploads/upload_files.h"

namespace symscan::server {

class ServerApp {
 public:
  static StatusOr<std::unique_ptr<ServerApp>> Start(const ServerConfig& config);
  ~ServerApp();
  int port() const { return port_; }
  int health_port() const { return health_port_; }
  void Shutdown();

 private:
  // Health status of both servers (overall and symscan.v1.Symscan).
  void SetServing(bool serving);
  explicit ServerApp(ServerConfig config) : config_(std::move(config)) {}
  void JanitorLoop();
  // Local upload files whose upload the store no longer knows (janitor).
  void RemoveOrphanUploadFiles();

  const ServerConfig config_;
  std::unique_ptr<JobStore> store_;
  std::unique_ptr<ObjectStore> objects_;  // --object-store, or null
  JobEvents events_;
  std::unique_ptr<UploadFiles> uploads_;
  std::unique_ptr<JobRunner> runner_;
  std::unique_ptr<StoreWatcher> watcher_;  // shared store: WatchJob of jobs on other replicas
  std::unique_ptr<ThreadPool> pool_;
  std::unique_ptr<SymscanService> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<grpc::Server> health_server_;  // --health-listen: plaintext, health only
  int port_ = 0;
  int health_port_ = 0;
  std::mutex mu_;  // guards stopping_
  std::condition_variable cv_;
  bool stopping_ = false;
  bool shut_down_ = false;
  std::uint64_t janitor_passes_ = 0;  // janitor thread only
  std::thread janitor_;
};

}  // namespace symscan::server
