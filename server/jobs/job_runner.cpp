#include "server/jobs/job_runner.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <mutex>

#include <spdlog/spdlog.h>

#include "server/logging/log_value.h"

#include "engine/core/threading.h"
#include "engine/io/atomic_file.h"
#include "engine/pipeline/run_job.h"
#include "server/convert/job_result.h"
#include "server/convert/parameters.h"
#include "server/convert/status.h"
#include "server/jobs/server_path.h"
#include "server/logging/log_context.h"
#include "server/uploads/sha256.h"

namespace symscan::server {
namespace fs = std::filesystem;
namespace {

void FsyncPath(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

v1::JobError ToJobError(const Status& s) {
  v1::JobError e;
  e.set_code(ToRpcCode(s.code()));
  e.set_message(s.message());
  return e;
}

}  // namespace

JobRunner::JobRunner(JobStore& store, JobEvents& events, UploadFiles& uploads, JobRunnerOptions options)
    : store_(store), events_(events), uploads_(uploads), options_(std::move(options)),
      results_dir_(options_.data_dir + "/results") {
  threads_per_job_ = options_.threads_per_job > 0 ? options_.threads_per_job
                                                  : std::max(1, HardwareThreads() / std::max(1, options_.workers));
}

std::string JobRunner::ResultDir(const v1::Job& job) const {
  const std::string dir = results_dir_ + "/" + job.id();
  // Results published before per-attempt directories lie directly in DATA/results/<id>/.
  std::error_code ec;
  if (fs::exists(dir + "/stored_result.pb", ec)) return dir;
  return dir + "/" + std::to_string(job.attempts());
}

static std::string ResultPrefix(const std::string& id, int attempt) { return "results/" + id + "/" + std::to_string(attempt) + "/"; }

StatusOr<std::string> JobRunner::LocalResultDir(const v1::Job& job) {
  const std::string dir = ResultDir(job);
  std::error_code ec;
  ObjectStore* objects = uploads_.objects();
  if (fs::exists(dir + "/stored_result.pb", ec) || !objects) return dir;
  // Published by another replica: fetch it (into a temporary directory renamed at the end, so
  // a concurrent fetch or a crash never leaves half a result here).
  const std::string prefix = ResultPrefix(job.id(), job.attempts());
  SYMSCAN_ASSIGN_OR_RETURN(std::vector<std::string> keys, objects->List(prefix));
  if (keys.empty()) return NotFoundError("job " + job.id() + ": no result under " + prefix + " in " + objects->Describe());
  static std::atomic<std::uint64_t> fetches{0};
  const std::string tmp = dir + ".fetch-" + std::to_string(::getpid()) + "-" + std::to_string(fetches++);
  for (const std::string& key : keys) {
    const std::string path = tmp + "/" + key.substr(prefix.size());
    fs::create_directories(fs::path(path).parent_path(), ec);
    if (Status s = objects->GetFile(key, path); !s.ok()) {
      fs::remove_all(tmp, ec);
      return s;
    }
  }
  fs::rename(tmp, dir, ec);
  if (ec) {
    fs::remove_all(tmp, ec);  // another fetch won the rename: use its copy
    if (!fs::exists(dir + "/stored_result.pb")) return InternalError("job " + job.id() + ": cannot place its result in " + dir);
  }
  return dir;
}

Status JobRunner::PutResult(const std::string& dir, const std::string& prefix) {
  ObjectStore* objects = uploads_.objects();
  std::vector<std::string> files;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
    if (it->is_regular_file()) files.push_back(fs::relative(it->path(), dir).string());
  if (ec) return InternalError("cannot list the result " + dir + ": " + ec.message());
  if (files.empty()) return InternalError("the result " + dir + " holds no files");
  std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) {
    return (a == "stored_result.pb") < (b == "stored_result.pb") || ((a == "stored_result.pb") == (b == "stored_result.pb") && a < b);
  });
  for (const std::string& f : files) {
    SYMSCAN_ASSIGN_OR_RETURN(const std::string sha, Sha256File(dir + "/" + f));
    SYMSCAN_RETURN_IF_ERROR(objects->PutFile(prefix + f, dir + "/" + f, sha));
  }
  return Status::Ok();
}

namespace {
// "<n>" or "<n>.tmp" -> n; -1 otherwise.
int AttemptOf(const std::string& name, bool& tmp) {
  tmp = name.size() > 4 && name.compare(name.size() - 4, 4, ".tmp") == 0;
  const std::string digits = tmp ? name.substr(0, name.size() - 4) : name;
  if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stoi(digits);
}
}  // namespace

void JobRunner::RemoveStaleAttempts(bool thorough) {
  // With a shared DATA, another replica may be writing DATA/results/<id>/<n>.tmp right now:
  // only directories of attempts that can never be published are removed.
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(results_dir_, ec)) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() == ".tmp") {  // the single-directory layout's leftovers
      fs::remove_all(e.path(), ec);
      continue;
    }
    if (!e.is_directory(ec)) continue;
    // Only directories with a temporary or more than one attempt need the store's word.
    std::vector<fs::path> entries;
    bool has_tmp = false;
    for (const auto& a : fs::directory_iterator(e.path(), ec)) {
      entries.push_back(a.path());
      has_tmp |= a.path().extension() == ".tmp";
    }
    if (!thorough && !has_tmp && entries.size() <= 1) continue;
    auto job = store_.GetJob(name);
    if (!job.ok()) {
      if (job.status().code() == StatusCode::kNotFound) fs::remove_all(e.path(), ec);
      continue;
    }
    bool removed = false;
    for (const fs::path& a : entries) {
      bool tmp = false;
      const int n = AttemptOf(a.filename().string(), tmp);
      if (n < 0) continue;  // the legacy layout's files
      const bool live = job->attempts() == n && (tmp ? job->state() == v1::JOB_STATE_RUNNING
                                                     : job->state() == v1::JOB_STATE_SUCCEEDED || job->state() == v1::JOB_STATE_RUNNING);
      if (!live) removed |= fs::remove_all(a, ec) > 0;
    }
    if (removed) fs::remove(e.path(), ec);  // if nothing is left
  }
}

JobRunner::~JobRunner() {
  StopClaiming();
  Drain(0);
}

void JobRunner::Start() {
  std::error_code ec;
  fs::create_directories(results_dir_, ec);
  // Leftovers of attempts that died mid-write never become results.
  RemoveStaleAttempts(/*thorough=*/true);
  for (int i = 0; i < options_.workers; ++i) threads_.emplace_back([this, i] { WorkerLoop(i); });
  heartbeat_ = std::thread([this] { HeartbeatLoop(); });
}

void JobRunner::HeartbeatLoop() {
  const int period = options_.heartbeat_ms > 0 ? options_.heartbeat_ms : std::max(50, options_.lease_ms / 3);
  std::unique_lock lock(mu_);
  while (!stop_heartbeat_) {
    std::vector<std::pair<std::string, int>> held;
    for (const auto& [key, r] : running_)
      if (!r.lost) held.emplace_back(key.first, r.attempt);
    lock.unlock();
    bool renewals_failed = false;
    for (const auto& [id, attempt] : held) {
      auto renewed = store_.RenewLease(id, attempt, NowMs(), options_.lease_ms);
      const StatusCode code = renewed.status().code();
      if (renewed.ok()) {
        if (renewed->cancel_requested) Cancel(id);
      } else if (code == StatusCode::kAborted || code == StatusCode::kFailedPrecondition || code == StatusCode::kNotFound) {
        spdlog::warn("job={} event=lease_lost attempt={} error={}", id, attempt, LogValue(renewed.status().ToString()));
        std::lock_guard relock(mu_);
        if (auto it = running_.find({id, attempt}); it != running_.end()) {
          it->second.lost = true;
          it->second.progress->RequestStop();
        }
      } else {
        // The store is unreachable: keep running; if the lease expires meanwhile, the publish is fenced.
        spdlog::warn("job={} event=lease_renewal_failed attempt={} error={}", id, attempt, LogValue(renewed.status().ToString()));
        renewals_failed = true;
      }
    }
    // Any replica requeues the jobs of a replica that died or stalled; not in a round whose
    // own renewals failed (this replica may be the one cut off, its clock the one that jumped).
    if (renewals_failed) {
      spdlog::warn("event=lease_sweep_skipped reason=\"lease renewals failed this round\"");
    } else if (auto expired = store_.RequeueExpiredLeases(NowMs()); !expired.ok()) {
      spdlog::warn("event=lease_sweep_failed error={}", LogValue(expired.status().ToString()));
    } else {
      for (const std::string& id : expired->requeued) spdlog::warn("job={} event=requeued reason=lease_expired", id);
      for (const std::string& id : expired->cancelled) spdlog::warn("job={} event=cancelled reason=lease_expired", id);
      if (!expired->requeued.empty()) Notify();
    }
    lock.lock();
    cv_.wait_for(lock, std::chrono::milliseconds(period), [this] { return stop_heartbeat_; });
  }
}

void JobRunner::Notify() {
  {
    std::lock_guard lock(mu_);
    wake_ = true;
  }
  cv_.notify_all();
}

void JobRunner::Cancel(const std::string& id) {
  std::lock_guard lock(mu_);
  for (auto& [key, r] : running_)
    if (key.first == id || r.parent == id) r.progress->RequestStop();
}

void JobRunner::StopClaiming() {
  claiming_ = false;
  cv_.notify_all();
}

bool JobRunner::LiveProgress(const std::string& id, std::string& stage, int& percent) const {
  std::shared_ptr<Live> live;
  {
    std::lock_guard lock(mu_);
    // The newest attempt running here.
    std::shared_ptr<Live> found;
    for (auto it = running_.lower_bound({id, 0}); it != running_.end() && it->first.first == id; ++it) found = it->second.live;
    if (!found) return false;
    live = found;
  }
  std::lock_guard lock(live->mu);
  if (live->stage.empty()) return false;
  stage = live->stage;
  percent = live->percent;
  return true;
}

int JobRunner::running() const {
  std::lock_guard lock(mu_);
  return static_cast<int>(running_.size());
}

void JobRunner::Drain(int grace_ms) {
  StopClaiming();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(grace_ms);
  auto busy = [this] {
    std::lock_guard lock(mu_);
    return !running_.empty() || claims_in_flight_ > 0;
  };
  while (busy() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  {
    std::lock_guard lock(mu_);
    grace_over_ = true;
    for (auto& [key, r] : running_) {
      spdlog::warn("job={} event=requeue reason=shutdown grace={}ms", key.first, grace_ms);
      r.shutting_down = true;
      r.progress->RequestStop();
    }
  }
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
  {
    std::lock_guard lock(mu_);
    stop_heartbeat_ = true;
  }
  cv_.notify_all();
  if (heartbeat_.joinable()) heartbeat_.join();
}

void JobRunner::RemoveResult(const std::string& id) {
  std::error_code ec;
  fs::remove_all(results_dir_ + "/" + id, ec);
  fs::remove_all(results_dir_ + "/" + id + ".tmp", ec);
  if (ObjectStore* objects = uploads_.objects())
    if (Status s = objects->DeletePrefix("results/" + id + "/"); !s.ok())
      spdlog::warn("job={} event=remove_result_failed error={}", id, LogValue(s.ToString()));
}

void JobRunner::Publish(const std::string& id, v1::JobEvent e) {
  e.set_time_ms(NowMs());
  events_.Publish(id, e);
}

void JobRunner::WorkerLoop(int index) {
  while (claiming_) {
    {
      // A claim in flight counts for Drain: the job it may return was claimed before the
      // shutdown began and gets the grace period (RunOne ends the count once it holds the job).
      std::lock_guard lock(mu_);
      ++claims_in_flight_;
    }
    auto claimed = store_.ClaimNextJob(NowMs(), LeaseOptions{options_.replica_id, options_.lease_ms});
    if (claimed.ok() && claimed->has_value()) {
      RunOne(std::move(**claimed));
      continue;
    }
    {
      std::lock_guard lock(mu_);
      --claims_in_flight_;
    }
    if (!claimed.ok()) spdlog::error("worker={} event=claim_failed error={}", index, LogValue(claimed.status().ToString()));
    std::unique_lock lock(mu_);
    cv_.wait_for(lock, std::chrono::milliseconds(500), [this] { return wake_ || !claiming_; });
    wake_ = false;
  }
}

std::shared_ptr<Progress> JobRunner::MakeProgress(const std::string& id, int attempt, std::shared_ptr<Live> current) {
  auto last_store = std::make_shared<std::chrono::steady_clock::time_point>();
  auto last_stage = std::make_shared<std::string>();
  return std::make_shared<Progress>([this, id, attempt, last_store, last_stage, current](const std::string& stage, int percent) {
    {
      // Threads of one stage report concurrently; the shown percent of a stage never goes back.
      std::lock_guard lock(current->mu);
      if (stage != current->stage || percent > current->percent) current->percent = percent;
      current->stage = stage;
    }
    v1::JobEvent e;
    e.mutable_stage()->set_stage(stage);
    e.mutable_stage()->set_percent(percent);
    Publish(id, e);
    const auto now = std::chrono::steady_clock::now();
    // The store copy is what GetJob shows; live progress goes through JobEvents. Stage
    // changes are stored at most every 0.5 s, percents every progress_store_interval_ms, so a
    // job of many short stages does not queue fsyncs in front of SubmitJob.
    const auto since = now - *last_store;
    if ((stage != *last_stage && since > std::chrono::milliseconds(500)) ||
        since > std::chrono::milliseconds(options_.progress_store_interval_ms)) {
      *last_stage = stage;
      *last_store = now;
      if (Status s = store_.UpdateProgress(id, attempt, stage, percent); !s.ok())
        spdlog::warn("job={} event=progress_store_failed error={}", id, LogValue(s.ToString()));
    }
  });
}

Status JobRunner::Execute(const v1::Job& job, const std::string& tmp, const std::string& published, Progress& progress) {
  const std::string& id = job.id();
  std::string input;
  SYMSCAN_ASSIGN_OR_RETURN(JobSpec spec, ToJobSpec(job.kind(), job.parameters(), threads_per_job_, options_.max_points));
  if (!job.parent_id().empty()) {
    // A tile whose tiled job ended (cancelled while queued, failed, deleted) is not needed.
    auto parent = store_.GetJob(job.parent_id());
    const bool gone = parent.ok() ? parent->state() == v1::JOB_STATE_SUCCEEDED || parent->state() == v1::JOB_STATE_FAILED ||
                                        parent->state() == v1::JOB_STATE_CANCELLED
                                  : parent.status().code() == StatusCode::kNotFound;
    if (gone) return CancelledError("its tiled job " + job.parent_id() + " has ended; the tile is not needed");
  }
  if (!job.upload_id().empty()) {
    SYMSCAN_ASSIGN_OR_RETURN(UploadRecord up, store_.GetUpload(job.upload_id()));
    SYMSCAN_ASSIGN_OR_RETURN(input, uploads_.EnsureLocal(up));
    spec.input_name = up.file_name;
  } else {
    SYMSCAN_ASSIGN_OR_RETURN(input, ResolveUnderRoot(options_.data_root, job.server_path()));
    spec.input_name = job.server_path();
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  // Twice: another replica's janitor may remove DATA/results/<id> as it empties it.
  for (int i = 0; i < 2 && !fs::is_directory(tmp + "/out"); ++i) fs::create_directories(tmp + "/out", ec);
  if (ec) return InternalError("cannot create " + tmp + ": " + ec.message());
  SYMSCAN_RETURN_IF_ERROR(spec.Validate());
  SYMSCAN_ASSIGN_OR_RETURN(JobOutcome outcome, spec.tiling.size > 0 ? RunTiled(job, spec, input, tmp + "/out", progress)
                                                                    : RunJob(input, spec, tmp + "/out", progress));
  SYMSCAN_ASSIGN_OR_RETURN(v1::StoredResult stored, BuildStoredResult(outcome, job, tmp + "/out"));
  SYMSCAN_RETURN_IF_ERROR(WriteFileAtomically(tmp + "/stored_result.pb", stored.SerializeAsString(), "JobRunner"));
  // The attempt's directory is complete on disk before FinishJob makes it the result.
  FsyncPath(tmp + "/out");
  FsyncPath(tmp);
  fs::remove_all(published, ec);
  fs::rename(tmp, published, ec);
  if (ec) return InternalError("cannot publish the result of job " + id + ": " + ec.message());
  FsyncPath(fs::path(published).parent_path().string());
  if (!uploads_.objects()) return Status::Ok();
  // Three tries a few seconds apart: a long job should not fail on one dropped request.
  Status put;
  for (int tries = 0; tries < 3; ++tries) {
    if (tries > 0) std::this_thread::sleep_for(std::chrono::seconds(2 * tries));
    put = PutResult(published, ResultPrefix(id, job.attempts()));
    if (put.ok() || put.code() != StatusCode::kUnavailable) break;
  }
  if (!put.ok()) return UnavailableError("cannot store the result of job " + id + " in object storage: " + put.message());
  return Status::Ok();
}

StatusOr<v1::Job> JobRunner::FinishFenced(const std::string& id, int attempt, v1::JobState state, const Status& status) {
  // A lost reply is not a lost job: retry while the store is unreachable, then ask it.
  StatusOr<v1::Job> finished = InternalError("not tried");
  for (int tries = 0; tries < 5; ++tries) {
    if (tries > 0) std::this_thread::sleep_for(std::chrono::milliseconds(500 * tries));
    finished = store_.FinishJob(id, attempt, state, ToJobError(status), NowMs());
    const StatusCode code = finished.status().code();
    if (finished.ok() || code == StatusCode::kAborted || code == StatusCode::kFailedPrecondition || code == StatusCode::kNotFound)
      break;
  }
  if (finished.ok()) return finished;
  if (finished.status().code() == StatusCode::kFailedPrecondition) {
    // Possibly our own commit whose reply was lost: the job then shows this attempt's end.
    auto now = store_.GetJob(id);
    if (now.ok() && now->attempts() == attempt && now->state() == state) return now;
  }
  return finished.status();
}

void JobRunner::RunOne(v1::Job job) {
  const std::string id = job.id();
  const int attempt = job.attempts();
  const ScopedLogJob log_job(id);
  // The latest stage reported, stored or not: GetJob shows it while the job runs, and a
  // finished job shows its last stage at 100 %.
  auto current = std::make_shared<Live>();
  std::shared_ptr<Progress> progress = MakeProgress(id, attempt, current);
  {
    std::lock_guard lock(mu_);
    // This replica still running an older attempt of the job (its lease lapsed while the
    // store was unreachable): that attempt has lost the job.
    for (auto it = running_.lower_bound({id, 0}); it != running_.end() && it->first.first == id; ++it) {
      it->second.lost = true;
      it->second.progress->RequestStop();
    }
    // Claimed after Drain's grace ran out (the claim was in flight): stop it at once, so the
    // shutdown does not wait for the whole job; it goes back to the queue.
    running_[{id, attempt}] = Running{progress, current, grace_over_, attempt, false, job.parent_id()};
    --claims_in_flight_;  // the claim that returned this job
    if (grace_over_) progress->RequestStop();
  }
  spdlog::info("job={} event=started attempt={} kind={} input={}", id, attempt, v1::JobKind_Name(job.kind()), LogValue(job.input()));
  {
    v1::JobEvent e;
    e.set_started(v1::JOB_STATE_RUNNING);
    Publish(id, e);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const std::string job_dir = results_dir_ + "/" + id;
  const std::string published = job_dir + "/" + std::to_string(attempt);
  const std::string tmp = published + ".tmp";
  Status status;
  try {
    status = Execute(job, tmp, published, *progress);
  } catch (const std::bad_alloc&) {
    status = ResourceExhaustedError("job " + id + ": out of memory");
  } catch (const std::exception& e) {
    status = InternalError("job " + id + ": " + e.what());
  } catch (...) {
    status = InternalError("job " + id + ": unknown exception");
  }
  // The attempt counts as running until its result is settled (published, discarded, or
  // handed back): Drain and running() wait for that, not only for the engine.
  struct Leave {
    JobRunner* runner;
    std::pair<std::string, int> key;
    void Now() {
      std::lock_guard lock(runner->mu_);
      runner->running_.erase(key);
    }
    ~Leave() { Now(); }
  } leave{this, {id, attempt}};
  bool requeue = false;
  bool lost = false;
  {
    std::lock_guard lock(mu_);
    Running& r = running_[{id, attempt}];
    requeue = r.shutting_down && status.code() == StatusCode::kCancelled;
    lost = r.lost;
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::error_code ec;
  auto discard = [&] {
    fs::remove_all(tmp, ec);
    fs::remove_all(published, ec);  // this attempt's own directory, if it got that far
    fs::remove(job_dir, ec);        // only if no other attempt's directory is in it
    if (uploads_.objects()) (void)uploads_.objects()->DeletePrefix(ResultPrefix(id, attempt));
  };
  if (!status.ok() || lost) discard();
  if (lost) {
    // Another attempt holds the job now: publish nothing, leave the job to it.
    spdlog::warn("job={} event=abandoned attempt={} reason=lease_lost seconds={:.2f}", id, attempt, secs);
    return;
  }
  if (requeue) {
    if (Status s = store_.RequeueJob(id, attempt); !s.ok()) spdlog::error("job={} event=requeue_failed error={}", id, LogValue(s.ToString()));
    leave.Now();
    v1::JobEvent e;
    e.set_message("the server is shutting down; the job was requeued and runs again after restart");
    Publish(id, e);
    spdlog::info("job={} event=requeued seconds={:.2f}", id, secs);
    return;
  }
  v1::JobState state = status.ok() ? v1::JOB_STATE_SUCCEEDED
                       : status.code() == StatusCode::kCancelled ? v1::JOB_STATE_CANCELLED
                                                                 : v1::JOB_STATE_FAILED;
  if (state == v1::JOB_STATE_CANCELLED && progress->stop_requested()) status = CancelledError("cancelled by CancelJob while running");
  if (state == v1::JOB_STATE_SUCCEEDED) {
    std::string stage;
    {
      std::lock_guard lock(current->mu);
      stage = current->stage;
    }
    if (!stage.empty()) {
      if (Status s = store_.UpdateProgress(id, attempt, stage, 100); !s.ok())
        spdlog::warn("job={} event=progress_store_failed error={}", id, LogValue(s.ToString()));
    }
  }
  auto finished = FinishFenced(id, attempt, state, status);
  if (!finished.ok()) {
    const StatusCode code = finished.status().code();
    // Fenced (another attempt holds the job): this attempt's result must go. Otherwise the
    // store's answer is unknown; the directory stays for RemoveStaleAttempts to judge.
    if (code == StatusCode::kAborted || code == StatusCode::kFailedPrecondition || code == StatusCode::kNotFound) discard();
    spdlog::error("job={} event=finish_refused attempt={} error={}", id, attempt, LogValue(finished.status().ToString()));
    return;
  }
  if (status.ok()) spdlog::info("job={} event=succeeded attempt={} seconds={:.2f}", id, attempt, secs);
  else spdlog::warn("job={} event={} attempt={} seconds={:.2f} error={}", id, state == v1::JOB_STATE_CANCELLED ? "cancelled" : "failed", attempt, secs, LogValue(status.ToString()));
  leave.Now();  // settled: a watcher told of the end finds the runner done with it
  v1::JobEvent e;
  e.mutable_finished()->set_state(state);
  if (!status.ok()) *e.mutable_finished()->mutable_error() = ToJobError(status);
  Publish(id, e);
}

}  // namespace symscan::server
