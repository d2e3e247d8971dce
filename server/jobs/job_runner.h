// JobRunner: the worker pool. Each of `workers` threads claims the best queued job from the
// JobStore, runs it with the engine (RunJob) capped at `threads_per_job` threads, and
// publishes its progress to JobEvents (live) and the store (stage changes, and at most
// every `progress_store_interval_ms` otherwise).
//
// Claims are leases (JobStore): a heartbeat thread renews the lease of every running job every
// `heartbeat_ms`, learns of cancels requested on other replicas, and requeues jobs whose
// lease expired (any replica's). A job whose lease this replica lost is stopped and never
// published: every store call names the claim's attempt (the fencing token).
//
// Results are all-or-nothing and per attempt: the engine writes
// DATA/results/<id>/<attempt>.tmp/, which is renamed to DATA/results/<id>/<attempt>/ and only
// then marked SUCCEEDED by FinishJob(attempt). If FinishJob is refused (another attempt holds
// the job) the directory is removed. Readers use the directory of the job's recorded attempt,
// so two replicas sharing DATA never read or overwrite each other's half-written results.
//
// With object storage (UploadFiles::objects()), the replicas share no directory: a worker
// fetches its input from there, puts the attempt's files under results/<id>/<attempt>/ (the
// stored result last) before FinishJob, and LocalResultDir fetches a result for streaming.
//
// Shutdown (SIGTERM): StopClaiming(), then Drain(grace) lets running jobs finish; jobs still
// running at the deadline are stopped and go back to QUEUED, for this or another replica.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "engine/core/progress.h"
#include "engine/pipeline/run_tiled_job.h"
#include "server/jobs/job_events.h"
#include "server/store/job_store.h"
#include "server/uploads/upload_files.h"

namespace symscan::server {

struct JobRunnerOptions {
  std::string data_dir = {};        // results under DATA/results, server paths under data_root
  std::string data_root = {};       // SubmitJob.server_path is relative to this
  int workers = 1;                  // jobs run at once; >= 0 (0 = this process runs none)
  int threads_per_job = 0;          // engine threads per job; 0 = hardware / workers
  std::uint64_t max_points = 1'000'000'000;  // per scan
  int progress_store_interval_ms = 2000;
  std::string replica_id = "local";  // the lease owner recorded with each claim
  int lease_ms = 30000;              // a claim expires this long after its last renewal; >= 100
  int heartbeat_ms = 0;              // lease renewal and expiry sweep period; 0 = lease_ms / 3
};

class JobRunner {
 public:
  JobRunner(JobStore& store, JobEvents& events, UploadFiles& uploads, JobRunnerOptions options);
  ~JobRunner();

  void Start();
  // Wakes an idle worker (a job was queued).
  void Notify();
  // Stops the job if it runs in this process (CancelJob already recorded the request), and
  // the tiles of it that run here.
  void Cancel(const std::string& id);
  void StopClaiming();
  // Waits up to `grace_ms` for running jobs, then stops and requeues the rest; joins workers.
  void Drain(int grace_ms);
  int running() const;
  int threads_per_job() const { return threads_per_job_; }
  // The latest stage and percent of a job running in this process, as WatchJob sees them (the
  // store's copy is written at most every progress_store_interval_ms). False if it is not.
  bool LiveProgress(const std::string& id, std::string& stage, int& percent) const;

  // The published result of `job` (its recorded attempt), in this replica's directory.
  std::string ResultDir(const v1::Job& job) const;
  // ResultDir, fetched from object storage first when another replica published it there.
  StatusOr<std::string> LocalResultDir(const v1::Job& job);
  // Removes a job's stored result (DeleteJob, retention).
  void RemoveResult(const std::string& id);
  // Removes result directories that can never be published: attempts that lost their job,
  // half-written attempts of a replica that died, results of deleted jobs. Directories that
  // another replica may still be writing are kept. Start runs it `thorough`ly (the store is
  // asked about every directory); the janitor asks only about directories holding a
  // temporary or several attempts.
  void RemoveStaleAttempts(bool thorough = false);

 private:
  struct Live {
    std::mutex mu;  // guards stage, percent
    std::string stage;
    int percent = 0;
  };
  struct Running {
    std::shared_ptr<Progress> progress;
    std::shared_ptr<Live> live;
    bool shutting_down = false;  // stopped by Drain: requeue, do not fail
    int attempt = 0;             // the claim's fencing token
    bool lost = false;           // the lease was lost: stop, publish nothing
    std::string parent;          // a tile's tiled job: cancelling that stops this too
  };
  void WorkerLoop(int index);
  void HeartbeatLoop();
  // Puts every file of `dir` under `prefix` in object storage, stored_result.pb last.
  Status PutResult(const std::string& dir, const std::string& prefix);
  void RunOne(v1::Job job);
  // The progress sink of one attempt: live events, the store copy at most every interval.
  std::shared_ptr<Progress> MakeProgress(const std::string& id, int attempt, std::shared_ptr<Live> current);
  // Input, engine, stored result, the attempt's directory published (and put in object storage).
  Status Execute(const v1::Job& job, const std::string& tmp, const std::string& published, Progress& progress);
  // FinishJob(attempt), retried while the store is unreachable; a lost reply of a commit that
  // happened is recognised from the job's state.
  StatusOr<v1::Job> FinishFenced(const std::string& id, int attempt, v1::JobState state, const Status& status);
  void Publish(const std::string& id, v1::JobEvent e);
  // Tiled jobs (tiled_job.cpp): plan, submit the tiles as child jobs, run queued ones here
  // while waiting, merge their results into `out_dir`.
  StatusOr<JobOutcome> RunTiled(const v1::Job& job, const JobSpec& spec, const std::string& input, const std::string& out_dir,
                                Progress& progress);
  StatusOr<std::vector<std::string>> SubmitTiles(const v1::Job& parent, const TiledJobPlan& plan);
  Status AwaitTiles(const v1::Job& parent, const std::vector<std::string>& ids, Progress& progress);
  void CancelTiles(const std::vector<std::string>& ids);

  JobStore& store_;
  JobEvents& events_;
  UploadFiles& uploads_;
  const JobRunnerOptions options_;
  const std::string results_dir_;
  int threads_per_job_;

  std::atomic<bool> claiming_{true};
  mutable std::mutex mu_;  // guards running_, wake_
  std::condition_variable cv_;
  bool wake_ = false;
  std::map<std::pair<std::string, int>, Running> running_;  // (job id, attempt)
  std::vector<std::thread> threads_;
  std::thread heartbeat_;
  bool stop_heartbeat_ = false;  // guarded by mu_
  bool grace_over_ = false;      // guarded by mu_: Drain stopped the running jobs
  int claims_in_flight_ = 0;     // guarded by mu_: ClaimNextJob calls not yet returned or not yet in running_
};

}  // namespace symscan::server
