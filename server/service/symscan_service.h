// SymscanService: the symscan.v1.Symscan gRPC service on the callback API. Reactor
// callbacks never block: store and file work is posted to a ThreadPool, and each stream
// keeps one read or write in flight. Every reactor finishes exactly once (also on cancel),
// and every handler runs inside a catch-all, so no failure reaches a client as UNKNOWN.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "server/jobs/job_events.h"
#include "server/jobs/job_runner.h"
#include "server/service/thread_pool.h"
#include "server/store/job_store.h"
#include "server/uploads/upload_files.h"
#include "symscan/v1/symscan.grpc.pb.h"

namespace symscan::server {

struct ServiceOptions {
  std::string token;                   // bearer token; empty = no authentication
  std::string data_root;               // SubmitJob.server_path root; empty = refused
  std::size_t max_queued = 1000;       // queued jobs before SubmitJob gives RESOURCE_EXHAUSTED
  int per_job_threads = 1;             // cap for Parameters.threads
  std::uint64_t max_points = 1'000'000'000;
};

class SymscanService final : public v1::Symscan::CallbackService {
 public:
  SymscanService(ServiceOptions options, JobStore& store, JobEvents& events, UploadFiles& uploads, JobRunner& runner,
                 ThreadPool& pool)
      : options_(std::move(options)), store_(store), events_(events), uploads_(uploads), runner_(runner), pool_(pool) {}

  grpc::ServerReadReactor<v1::UploadScanRequest>* UploadScan(grpc::CallbackServerContext* ctx,
                                                             v1::UploadScanResponse* response) override;
  grpc::ServerUnaryReactor* QueryUpload(grpc::CallbackServerContext* ctx, const v1::QueryUploadRequest* request,
                                        v1::QueryUploadResponse* response) override;
  grpc::ServerUnaryReactor* SubmitJob(grpc::CallbackServerContext* ctx, const v1::SubmitJobRequest* request,
                                      v1::Job* response) override;
  grpc::ServerUnaryReactor* GetJob(grpc::CallbackServerContext* ctx, const v1::GetJobRequest* request,
                                   v1::Job* response) override;
  grpc::ServerUnaryReactor* ListJobs(grpc::CallbackServerContext* ctx, const v1::ListJobsRequest* request,
                                     v1::ListJobsResponse* response) override;
  grpc::ServerUnaryReactor* CancelJob(grpc::CallbackServerContext* ctx, const v1::CancelJobRequest* request,
                                      v1::Job* response) override;
  grpc::ServerUnaryReactor* DeleteJob(grpc::CallbackServerContext* ctx, const v1::DeleteJobRequest* request,
                                      v1::DeleteJobResponse* response) override;
  grpc::ServerWriteReactor<v1::JobEvent>* WatchJob(grpc::CallbackServerContext* ctx,
                                                   const v1::WatchJobRequest* request) override;
  grpc::ServerWriteReactor<v1::ResultChunk>* StreamResults(grpc::CallbackServerContext* ctx,
                                                           const v1::StreamResultsRequest* request) override;

  // Shared with the reactors (symscan_service.cpp).
  grpc::Status Authorize(grpc::CallbackServerContext* ctx) const;
  const ServiceOptions& options() const { return options_; }
  JobStore& store() { return store_; }
  JobEvents& events() { return events_; }
  UploadFiles& uploads() { return uploads_; }
  JobRunner& runner() { return runner_; }
  ThreadPool& pool() { return pool_; }

  // Shutdown, first step: SubmitJob and new uploads are refused with UNAVAILABLE and a hint
  // to retry elsewhere or later; running work and open streams go on.
  void BeginDrain() { draining_ = true; }
  bool draining() const { return draining_; }
  // Shutdown, after the jobs drained: every WatchJob and StreamResults stream ends with
  // UNAVAILABLE and a message saying how to resume, instead of gRPC's own cancellation.
  void CloseStreams();
  bool closing() const { return closing_; }

 private:
  // Runs `body` on the pool and finishes the unary call with its status (exceptions -> INTERNAL).
  grpc::ServerUnaryReactor* Unary(grpc::CallbackServerContext* ctx, std::function<Status()> body);
  Status DoSubmit(const v1::SubmitJobRequest& request, v1::Job& job);
  // A running job's stage and percent as this process last saw them (JobRunner::LiveProgress).
  void OverlayLiveProgress(v1::Job& job) const;

  const ServiceOptions options_;
  JobStore& store_;
  JobEvents& events_;
  UploadFiles& uploads_;
  JobRunner& runner_;
  ThreadPool& pool_;
  std::atomic<bool> draining_{false};
  std::atomic<bool> closing_{false};
};

}  // namespace symscan::server
