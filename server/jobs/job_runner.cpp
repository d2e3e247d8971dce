#include "server/jobs/job_runner.h"

#include <fcntl.h>
#include <unistd.h>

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
    for (const auto& [id, r] : running_)
      if (!r.lost) held.emplace_back(id, r.attempt);
    lock.unlock();
    for (const auto& [id, attempt] : held) {
      auto renewed = store_.RenewLease(id, attempt, NowMs(), options_.lease_ms);
      const StatusCode code = renewed.status().code();
      if (renewed.ok()) {
        if (renewed->cancel_requested) Cancel(id);
      } else if (code == StatusCode::kAborted || code == StatusCode::kFailedPrecondition || code == StatusCode::kNotFound) {
        spdlog::warn("job={} event=lease_lost attempt={} error={}", id, attempt, LogValue(renewed.status().ToString()));
        std::lock_guard relock(mu_);
        if (auto it = running_.find(id); it != running_.end() && it->second.attempt == attempt) {
          it->second.lost = true;
          it->second.progress->RequestStop();
        }
      } else {
        // The store is unreachable: keep running; if the lease expires meanwhile, the publish is fenced.
        spdlog::warn("job={} event=lease_renewal_failed attempt={} error={}", id, attempt, LogValue(renewed.status().ToString()));
      }
    }
    // Any replica requeues the jobs of a replica that died or stalled.
    if (auto expired = store_.RequeueExpiredLeases(NowMs()); !expired.ok()) {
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
  if (auto it = running_.find(id); it != running_.end()) it->second.progress->RequestStop();
}

void JobRunner::StopClaiming() {
  claiming_ = false;
  cv_.notify_all();
}

bool JobRunner::LiveProgress(const std::string& id, std::string& stage, int& percent) const {
  std::shared_ptr<Live> live;
  {
    std::lock_guard lock(mu_);
    const auto it = running_.find(id);
    if (it == running_.end() || !it->second.live) return false;
    live = it->second.live;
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
  while (running() > 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  {
    std::lock_guard lock(mu_);
    for (auto& [id, r] : running_) {
      spdlog::warn("job={} event=requeue reason=shutdown grace={}ms", id, grace_ms);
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
}

void JobRunner::Publish(const std::string& id, v1::JobEvent e) {
  e.set_time_ms(NowMs());
  events_.Publish(id, e);
}

void JobRunner::WorkerLoop(int index) {
  while (claiming_) {
    auto claimed = store_.ClaimNextJob(NowMs(), LeaseOptions{options_.replica_id, options_.lease_ms});
    if (!claimed.ok()) {
      spdlog::error("worker={} event=claim_failed error={}", index, LogValue(claimed.status().ToString()));
    } else if (claimed->has_value()) {
      RunOne(std::move(**claimed));
      continue;
    }
    std::unique_lock lock(mu_);
    cv_.wait_for(lock, std::chrono::milliseconds(500), [this] { return wake_ || !claiming_; });
    wake_ = false;
  }
}

void JobRunner::RunOne(v1::Job job) {
  const std::string id = job.id();
  const int attempt = job.attempts();
  const ScopedLogJob log_job(id);
  auto last_store = std::make_shared<std::chrono::steady_clock::time_point>();
  auto last_stage = std::make_shared<std::string>();
  // The latest stage reported, stored or not: GetJob shows it while the job runs, and a
  // finished job shows its last stage at 100 %.
  auto current = std::make_shared<Live>();
  auto progress = std::make_shared<Progress>([this, id, attempt, last_store, last_stage, current](const std::string& stage, int percent) {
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
  {
    std::lock_guard lock(mu_);
    running_[id] = Running{progress, current, false, attempt, false};
  }
  spdlog::info("job={} event=started attempt={} kind={} input={}", id, job.attempts(), v1::JobKind_Name(job.kind()), LogValue(job.input()));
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
    std::string input;
    StatusOr<JobSpec> spec = ToJobSpec(job.kind(), job.parameters(), threads_per_job_, options_.max_points);
    if (!spec.ok()) {
      status = spec.status();
    } else if (!job.upload_id().empty()) {
      auto up = store_.GetUpload(job.upload_id());
      if (!up.ok()) status = up.status();
      else {
        input = uploads_.DataPath(*up);
        spec->input_name = up->file_name;
      }
    } else {
      auto resolved = ResolveUnderRoot(options_.data_root, job.server_path());
      if (!resolved.ok()) status = resolved.status();
      else {
        input = *resolved;
        spec->input_name = job.server_path();
      }
    }
    if (status.ok()) {
      std::error_code ec;
      fs::remove_all(tmp, ec);
      // Twice: another replica's janitor may remove DATA/results/<id> as it empties it.
      for (int i = 0; i < 2 && !fs::is_directory(tmp + "/out"); ++i) fs::create_directories(tmp + "/out", ec);
      if (ec) status = InternalError("cannot create " + tmp + ": " + ec.message());
    }
    if (status.ok()) {
      StatusOr<JobOutcome> outcome = RunJob(input, *spec, tmp + "/out", *progress);
      if (!outcome.ok()) {
        status = outcome.status();
      } else {
        StatusOr<v1::StoredResult> stored = BuildStoredResult(*outcome, job, tmp + "/out");
        if (!stored.ok()) status = stored.status();
        else status = WriteFileAtomically(tmp + "/stored_result.pb", stored->SerializeAsString(), "JobRunner");
      }
    }
    if (status.ok()) {
      // The attempt's directory is complete on disk before FinishJob makes it the result.
      FsyncPath(tmp + "/out");
      FsyncPath(tmp);
      std::error_code ec;
      fs::remove_all(published, ec);
      fs::rename(tmp, published, ec);
      if (ec) status = InternalError("cannot publish the result of job " + id + ": " + ec.message());
      FsyncPath(job_dir);
    }
  } catch (const std::bad_alloc&) {
    status = ResourceExhaustedError("job " + id + ": out of memory");
  } catch (const std::exception& e) {
    status = InternalError("job " + id + ": " + e.what());
  } catch (...) {
    status = InternalError("job " + id + ": unknown exception");
  }
  bool requeue = false;
  bool lost = false;
  {
    std::lock_guard lock(mu_);
    requeue = running_[id].shutting_down && status.code() == StatusCode::kCancelled;
    lost = running_[id].lost;
    running_.erase(id);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::error_code ec;
  if (!status.ok()) {
    fs::remove_all(tmp, ec);
    fs::remove(job_dir, ec);  // only if no other attempt's directory is in it
  }
  if (lost) {
    // Another attempt holds the job now: publish nothing, leave the job to it.
    fs::remove_all(tmp, ec);
    fs::remove_all(published, ec);
    fs::remove(job_dir, ec);
    spdlog::warn("job={} event=abandoned attempt={} reason=lease_lost seconds={:.2f}", id, attempt, secs);
    return;
  }
  if (requeue) {
    if (Status s = store_.RequeueJob(id, attempt); !s.ok()) spdlog::error("job={} event=requeue_failed error={}", id, LogValue(s.ToString()));
    v1::JobEvent e;
    e.set_message("the server is shutting down; the job was requeued and runs again after restart");
    Publish(id, e);
    spdlog::info("job={} event=requeued seconds={:.2f}", id, secs);
    return;
  }
  v1::JobState state = status.ok() ? v1::JOB_STATE_SUCCEEDED
                       : status.code() == StatusCode::kCancelled ? v1::JOB_STATE_CANCELLED
                                                                 : v1::JOB_STATE_FAILED;
  if (state == v1::JOB_STATE_CANCELLED) status = CancelledError("cancelled by CancelJob while running");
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
  auto finished = store_.FinishJob(id, attempt, state, ToJobError(status), NowMs());
  if (!finished.ok()) {
    // Fenced: the lease expired (a stall longer than lease_ms) and another attempt holds the job.
    fs::remove_all(published, ec);
    fs::remove(job_dir, ec);
    spdlog::error("job={} event=finish_refused attempt={} error={}", id, attempt, LogValue(finished.status().ToString()));
    return;
  }
  if (status.ok()) spdlog::info("job={} event=succeeded seconds={:.2f}", id, secs);
  else spdlog::warn("job={} event={} seconds={:.2f} error={}", id, state == v1::JOB_STATE_CANCELLED ? "cancelled" : "failed", secs, LogValue(status.ToString()));
  v1::JobEvent e;
  e.mutable_finished()->set_state(state);
  if (!status.ok()) *e.mutable_finished()->mutable_error() = ToJobError(status);
  Publish(id, e);
}

}  // namespace symscan::server
