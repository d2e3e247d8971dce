#include "server/service/symscan_service.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <deque>
#include <mutex>

#include <spdlog/spdlog.h>

#include "server/convert/parameters.h"
#include "server/convert/status.h"
#include "server/jobs/ids.h"
#include "server/jobs/request_checks.h"
#include "server/jobs/server_path.h"
#include "server/logging/log_value.h"
#include "server/service/result_plan.h"

namespace symscan::server {
namespace {

constexpr std::size_t kMaxChunkBytes = 1 << 20;

// An upload's identity for idempotency: its content and the reader its extension selects.
std::string UploadIdentity(const UploadRecord& u) {
  std::string ext = u.file_name.substr(u.file_name.rfind('.') + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return "sha256:" + u.sha256 + "." + ext;
}

Status DrainingError(const std::string& what) {
  return UnavailableError("symscan-server is shutting down: " + what +
                          " is not accepted; retry on another replica, or here once it has restarted");
}

// Runs `body`, turning escaping exceptions into INTERNAL (a handler never answers UNKNOWN).
Status Guarded(const std::function<Status()>& body) {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return ResourceExhaustedError("out of memory");
  } catch (const std::exception& e) {
    return InternalError(std::string("internal error: ") + e.what());
  } catch (...) {
    return InternalError("internal error");
  }
}

bool IsFinished(v1::JobState s) {
  return s == v1::JOB_STATE_SUCCEEDED || s == v1::JOB_STATE_FAILED || s == v1::JOB_STATE_CANCELLED;
}

// Deletes a reactor after both OnDone and its last pool task, whichever comes later.
class Lifetime {
 public:
  void AddTask() {
    std::lock_guard lock(mu_);
    ++tasks_;
  }
  // True: the caller must delete the reactor now.
  bool TaskDone() {
    std::lock_guard lock(mu_);
    return --tasks_ == 0 && done_;
  }
  bool Done() {
    std::lock_guard lock(mu_);
    done_ = true;
    return tasks_ == 0;
  }

 private:
  std::mutex mu_;  // guards tasks_, done_
  int tasks_ = 0;
  bool done_ = false;
};

class UploadReactor final : public grpc::ServerReadReactor<v1::UploadScanRequest> {
 public:
  UploadReactor(SymscanService& svc, v1::UploadScanResponse* response, const grpc::Status& initial)
      : svc_(svc), response_(response) {
    if (!initial.ok()) {
      Finish(initial);
      return;
    }
    StartRead(&request_);
  }

  void OnReadDone(bool ok) override {
    life_.AddTask();
    svc_.pool().Post([this, ok] {
      if (!ok) {
        // The client half-closed (or vanished) without UploadFinish: what was written is
        // synced and committed, and the response says where to resume.
        if (!session_) {
          Finish(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "UploadScan: the stream ended before UploadStart"));
        } else {
          const Status s = Guarded([this] { return session_->Sync(); });
          FillResponse();
          session_.reset();  // the upload is free for a resuming stream before we answer
          Finish(ToGrpcStatus(s));
        }
      } else {
        const Status s = Guarded([this] { return Handle(); });
        if (!s.ok()) {
          if (session_) {
            spdlog::warn("upload={} event=refused error={}", session_->record().id, LogValue(s.ToString()));
            (void)session_->Sync();
            session_.reset();
          }
          Finish(ToGrpcStatus(s));
        } else if (finished_) {
          spdlog::info("upload={} event=complete bytes={} sha256={}", session_->record().id, session_->written(),
                       session_->record().sha256);
          session_.reset();
          Finish(grpc::Status::OK);
        } else {
          StartRead(&request_);
        }
      }
      if (life_.TaskDone()) delete this;
    });
  }

  void OnDone() override {
    if (life_.Done()) delete this;
  }

 private:
  void FillResponse() {
    response_->set_upload_id(session_->record().id);
    response_->set_committed_size(session_->record().committed);
    response_->set_sha256(session_->record().sha256);
  }

  Status Handle() {
    switch (request_.kind_case()) {
      case v1::UploadScanRequest::kStart: {
        if (session_) return InvalidArgumentError("UploadScan: start sent twice");
        const v1::UploadStart& st = request_.start();
        if (!st.upload_id().empty()) SYMSCAN_RETURN_IF_ERROR(CheckId("start.upload_id", st.upload_id()));
        SYMSCAN_RETURN_IF_ERROR(CheckText("start.file_name", st.file_name()));
        SYMSCAN_RETURN_IF_ERROR(CheckScanExtension("start.file_name", st.file_name()));
        if (svc_.draining()) return DrainingError("a new upload stream");
        bool resumed = false;
        StatusOr<std::unique_ptr<UploadSession>> u = NotFoundError("");
        if (!st.upload_id().empty()) {
          u = svc_.uploads().Resume(st.upload_id());
          resumed = u.ok();
        }
        if (!u.ok() && u.status().code() == StatusCode::kNotFound)
          u = svc_.uploads().Start(st.upload_id(), st.file_name(), st.total_size(), NowMs());
        if (!u.ok()) return u.status();
        session_ = std::move(u).value();
        const UploadRecord& r = session_->record();
        if (resumed && st.total_size() != r.total_size)
          return FailedPreconditionError("start.total_size " + std::to_string(st.total_size()) + " differs from upload " +
                                         r.id + "'s " + std::to_string(r.total_size) + " bytes");
        if (resumed && st.file_name() != r.file_name)
          return FailedPreconditionError("start.file_name " + LogValue(st.file_name()) + " differs from upload " + r.id +
                                         "'s " + LogValue(r.file_name) + " (a resumed upload keeps its name)");
        spdlog::info("upload={} event={} file={} size={} committed={}", r.id, resumed ? "resume" : "start",
                     LogValue(r.file_name), r.total_size, r.committed);
        break;
      }
      case v1::UploadScanRequest::kChunk: {
        if (!session_) return InvalidArgumentError("UploadScan: the first message must be start");
        const std::string& data = request_.chunk().data();
        if (data.size() > kMaxChunkBytes)
          return InvalidArgumentError("chunk.data has " + std::to_string(data.size()) + " bytes; at most 1048576 per chunk");
        SYMSCAN_RETURN_IF_ERROR(session_->Append(request_.chunk().offset(), data));
        break;
      }
      case v1::UploadScanRequest::kFinish:
        if (!session_) return InvalidArgumentError("UploadScan: the first message must be start");
        SYMSCAN_RETURN_IF_ERROR(session_->Finish(request_.finish().sha256()));
        finished_ = true;
        break;
      default:
        return InvalidArgumentError("UploadScan: empty message (set start, chunk or finish)");
    }
    FillResponse();
    return Status::Ok();
  }

  SymscanService& svc_;
  v1::UploadScanResponse* response_;
  v1::UploadScanRequest request_;
  std::unique_ptr<UploadSession> session_;  // touched only by the one task or read in flight
  bool finished_ = false;
  Lifetime life_;
};

class WatchReactor final : public grpc::ServerWriteReactor<v1::JobEvent> {
 public:
  WatchReactor(SymscanService& svc, std::string id, const grpc::Status& initial) : svc_(svc), id_(std::move(id)) {
    if (!initial.ok()) {
      finish_called_ = true;
      Finish(initial);
      return;
    }
    // Subscribe first, then read the store: an event between the two is seen twice, never lost.
    token_ = svc_.events().Subscribe(id_, [this](const v1::JobEvent& e) { Enqueue(e); }, [this] { Close(); });
    // Opened after CloseStreams ran: close it now (checked after Subscribe, so none slips by).
    if (svc_.closing()) Close();
    life_.AddTask();
    svc_.pool().Post([this] {
      Snapshot();
      if (life_.TaskDone()) delete this;
    });
  }

  void OnWriteDone(bool ok) override {
    std::lock_guard lock(mu_);
    writing_ = false;
    if (!ok) return FinishLocked(grpc::Status(grpc::StatusCode::CANCELLED, "WatchJob: the client went away"));
    if (current_.has_finished()) return FinishLocked(grpc::Status::OK);
    if (closing_ && queue_.empty()) return FinishLocked(ClosedStatus());
    MaybeWriteLocked();
  }

  void OnCancel() override {
    std::lock_guard lock(mu_);
    if (!writing_) FinishLocked(grpc::Status(grpc::StatusCode::CANCELLED, "WatchJob: cancelled by the client"));
  }

  void OnDone() override {
    if (token_ != 0) svc_.events().Unsubscribe(token_);
    if (life_.Done()) delete this;
  }

 private:
  void Snapshot() {
    StatusOr<v1::Job> job = svc_.store().GetJob(id_);
    std::lock_guard lock(mu_);
    if (!job.ok()) return FinishLocked(ToGrpcStatus(job.status()));
    std::vector<v1::JobEvent> snap;
    const std::int64_t now = NowMs();
    auto add = [&] { return &snap.emplace_back(); };
    if (job->state() == v1::JOB_STATE_QUEUED) {
      auto* e = add();
      e->set_time_ms(now);
      e->set_queued(v1::JOB_STATE_QUEUED);
    } else if (job->state() == v1::JOB_STATE_RUNNING) {
      auto* e = add();
      e->set_time_ms(now);
      e->set_started(v1::JOB_STATE_RUNNING);
      if (!job->stage().empty()) {
        auto* s = add();
        s->set_time_ms(now);
        s->mutable_stage()->set_stage(job->stage());
        s->mutable_stage()->set_percent(job->percent());
      }
    } else if (IsFinished(job->state())) {
      auto* e = add();
      e->set_time_ms(job->end_time_ms());
      e->mutable_finished()->set_state(job->state());
      if (job->has_error()) *e->mutable_finished()->mutable_error() = job->error();
    }
    snapshot_done_ = true;
    for (auto& e : snap) QueueLocked(std::move(e));
    for (auto& e : early_) QueueLocked(std::move(e));
    early_.clear();
    MaybeWriteLocked();
  }

  void Enqueue(const v1::JobEvent& e) {
    std::lock_guard lock(mu_);
    if (finish_called_) return;
    if (!snapshot_done_) {
      early_.push_back(e);
      return;
    }
    QueueLocked(e);
    MaybeWriteLocked();
  }

  // Every event once: an event published between Subscribe and the store read appears in both
  // (dropped here), a state is announced once, and a stage percent that is not new is not
  // sent again. A slow client gets the latest percent of a stage, not a backlog of every percent.
  void QueueLocked(v1::JobEvent e) {
    if (e.has_queued()) {
      if (announced_queued_ || announced_started_) return;
      announced_queued_ = true;
    } else if (e.has_started()) {
      if (announced_started_) return;
      announced_started_ = true;
    } else if (e.has_stage()) {
      if (e.stage().stage() == last_stage_ && e.stage().percent() <= last_percent_) return;
      last_stage_ = e.stage().stage();
      last_percent_ = e.stage().percent();
      if (!queue_.empty() && queue_.back().has_stage() && queue_.back().stage().stage() == e.stage().stage()) {
        queue_.back() = std::move(e);
        return;
      }
    } else if (e.has_finished()) {
      if (announced_finished_) return;
      announced_finished_ = true;
    }
    queue_.push_back(std::move(e));
  }

  // The server is shutting down (SymscanService::CloseStreams): what is queued is sent, then
  // the stream ends with UNAVAILABLE and how to go on.
  void Close() {
    std::lock_guard lock(mu_);
    if (finish_called_) return;
    closing_ = true;
    if (!writing_ && queue_.empty()) FinishLocked(ClosedStatus());
  }

  grpc::Status ClosedStatus() const {
    return {grpc::StatusCode::UNAVAILABLE, "symscan-server is shutting down; job " + id_ +
                                               " is kept in the store (a running job was requeued): call WatchJob again, "
                                               "on another replica or once this one has restarted"};
  }

  void MaybeWriteLocked() {
    if (writing_ || finish_called_ || queue_.empty()) return;
    current_ = std::move(queue_.front());
    queue_.pop_front();
    writing_ = true;
    StartWrite(&current_);
  }

  void FinishLocked(const grpc::Status& s) {
    if (finish_called_) return;
    finish_called_ = true;
    Finish(s);
  }

  SymscanService& svc_;
  const std::string id_;
  std::uint64_t token_ = 0;
  std::mutex mu_;  // guards everything below
  std::deque<v1::JobEvent> queue_;
  std::vector<v1::JobEvent> early_;  // live events before the snapshot was queued
  v1::JobEvent current_;             // the write in flight
  bool writing_ = false;
  bool snapshot_done_ = false;
  bool finish_called_ = false;
  bool closing_ = false;
  bool announced_queued_ = false, announced_started_ = false, announced_finished_ = false;
  std::string last_stage_;
  int last_percent_ = -1;
  Lifetime life_;
};

class ResultsReactor final : public grpc::ServerWriteReactor<v1::ResultChunk> {
 public:
  ResultsReactor(SymscanService& svc, const v1::StreamResultsRequest& request, const grpc::Status& initial)
      : svc_(svc), request_(request) {
    if (!initial.ok()) {
      Finish(initial);
      return;
    }
    Post(true);
  }

  void OnWriteDone(bool ok) override {
    if (!ok) {
      spdlog::info("job={} event=results_interrupted next_index={}", LogValue(request_.id()), index_);
      Finish(grpc::Status(grpc::StatusCode::CANCELLED, "StreamResults: the client went away"));
      return;
    }
    ++index_;
    Post(false);
  }

  void OnCancel() override { cancelled_ = true; }

  void OnDone() override {
    if (life_.Done()) delete this;
  }

 private:
  void Post(bool first) {
    life_.AddTask();
    svc_.pool().Post([this, first] {
      const Status s = Guarded([&] { return first ? Load() : Status::Ok(); });
      if (!s.ok()) Finish(ToGrpcStatus(s));
      else Next();
      if (life_.TaskDone()) delete this;
    });
  }

  Status Load() {
    SYMSCAN_ASSIGN_OR_RETURN(v1::Job job, svc_.store().GetJob(request_.id()));
    if (job.state() != v1::JOB_STATE_SUCCEEDED)
      return FailedPreconditionError("job " + job.id() + " is " + v1::JobState_Name(job.state()) +
                                     "; results exist once it has succeeded");
    SYMSCAN_ASSIGN_OR_RETURN(const std::string dir, svc_.runner().LocalResultDir(job));
    SYMSCAN_ASSIGN_OR_RETURN(ResultPlan plan, ResultPlan::Load(dir, request_.view()));
    if (request_.start_index() > plan.size())
      return InvalidArgumentError("start_index " + std::to_string(request_.start_index()) + " is past the last chunk (" +
                                  std::to_string(plan.size()) + " chunks)");
    plan_ = std::move(plan);
    index_ = request_.start_index();
    return Status::Ok();
  }

  // Writes chunk index_ or finishes; the last thing it does is StartWrite or Finish.
  void Next() {
    if (cancelled_) return Finish(grpc::Status(grpc::StatusCode::CANCELLED, "StreamResults: cancelled by the client"));
    if (index_ >= plan_->size()) return Finish(grpc::Status::OK);
    if (svc_.closing())
      return Finish(grpc::Status(grpc::StatusCode::UNAVAILABLE,
                                 "symscan-server is shutting down: call StreamResults again with start_index " +
                                     std::to_string(index_) + ", on another replica or once this one has restarted"));
    StatusOr<v1::ResultChunk> c = [&]() -> StatusOr<v1::ResultChunk> {
      try {
        return plan_->Chunk(index_);
      } catch (const std::exception& e) {
        return InternalError(std::string("StreamResults: ") + e.what());
      }
    }();
    if (!c.ok()) return Finish(ToGrpcStatus(c.status()));
    current_ = std::move(c).value();
    StartWrite(&current_);
  }

  SymscanService& svc_;
  const v1::StreamResultsRequest request_;
  std::optional<ResultPlan> plan_;
  std::uint64_t index_ = 0;
  v1::ResultChunk current_;
  std::atomic<bool> cancelled_{false};
  Lifetime life_;
};

}  // namespace

grpc::Status SymscanService::Authorize(grpc::CallbackServerContext* ctx) const {
  if (options_.token.empty()) return grpc::Status::OK;
  const auto& md = ctx->client_metadata();
  const auto it = md.find("authorization");
  if (it == md.end()) return {grpc::StatusCode::UNAUTHENTICATED, "this server requires a bearer token (authorization metadata)"};
  // "Bearer <token>"; the scheme is case-insensitive (RFC 7235), the token is not.
  const std::string_view value(it->second.data(), it->second.size());
  constexpr std::string_view kScheme = "bearer ";
  if (value.size() < kScheme.size() ||
      !std::equal(kScheme.begin(), kScheme.end(), value.begin(),
                  [](char a, char b) { return a == std::tolower(static_cast<unsigned char>(b)); }))
    return {grpc::StatusCode::UNAUTHENTICATED, "the authorization metadata must be 'Bearer <token>'"};
  const std::string expected = options_.token;
  const std::string got(value.substr(kScheme.size()));
  unsigned diff = got.size() != expected.size() ? 1u : 0u;
  for (std::size_t i = 0; i < std::min(got.size(), expected.size()); ++i) diff |= static_cast<unsigned>(got[i] ^ expected[i]);
  if (diff != 0) return {grpc::StatusCode::UNAUTHENTICATED, "the bearer token is not valid"};
  return grpc::Status::OK;
}

grpc::ServerUnaryReactor* SymscanService::Unary(grpc::CallbackServerContext* ctx, std::function<Status()> body) {
  grpc::ServerUnaryReactor* r = ctx->DefaultReactor();
  if (grpc::Status a = Authorize(ctx); !a.ok()) {
    r->Finish(a);
    return r;
  }
  pool_.Post([r, body = std::move(body)] { r->Finish(ToGrpcStatus(Guarded(body))); });
  return r;
}

grpc::ServerReadReactor<v1::UploadScanRequest>* SymscanService::UploadScan(grpc::CallbackServerContext* ctx,
                                                                           v1::UploadScanResponse* response) {
  return new UploadReactor(*this, response, Authorize(ctx));
}

grpc::ServerUnaryReactor* SymscanService::QueryUpload(grpc::CallbackServerContext* ctx, const v1::QueryUploadRequest* request,
                                                      v1::QueryUploadResponse* response) {
  return Unary(ctx, [this, request, response]() -> Status {
    SYMSCAN_RETURN_IF_ERROR(CheckId("upload_id", request->upload_id()));
    SYMSCAN_ASSIGN_OR_RETURN(UploadRecord u, store_.GetUpload(request->upload_id()));
    response->set_upload_id(u.id);
    response->set_committed_offset(u.committed);
    response->set_total_size(u.total_size);
    response->set_complete(u.complete);
    if (u.complete) response->set_sha256(u.sha256);
    response->set_file_name(u.file_name);
    return Status::Ok();
  });
}

Status SymscanService::DoSubmit(const v1::SubmitJobRequest& req, v1::Job& job) {
  if (req.idempotency_key().size() > 256) return InvalidArgumentError("idempotency_key is longer than 256 bytes");
  SYMSCAN_RETURN_IF_ERROR(CheckText("idempotency_key", req.idempotency_key()));
  if (req.kind() != v1::JOB_KIND_DETECT && req.kind() != v1::JOB_KIND_FEATURES)
    return InvalidArgumentError("kind: set JOB_KIND_DETECT or JOB_KIND_FEATURES (got " + std::to_string(req.kind()) + ")");
  if (draining_) return DrainingError("SubmitJob");
  if (req.parameters().has_tile())
    return InvalidArgumentError("parameters.tile is set by a tiled job on its tiles; set parameters.tile_size instead");
  if (req.parameters().has_tile_overlap() && req.parameters().tile_size() <= 0)
    return InvalidArgumentError("parameters.tile_overlap needs parameters.tile_size > 0");
  v1::Job j;
  std::string content;  // the input's identity for idempotency: the upload's sha256, or the path
  switch (req.input_case()) {
    case v1::SubmitJobRequest::kUploadId: {
      SYMSCAN_RETURN_IF_ERROR(CheckId("upload_id", req.upload_id()));
      SYMSCAN_ASSIGN_OR_RETURN(UploadRecord u, store_.GetUpload(req.upload_id()));
      if (!u.complete)
        return FailedPreconditionError("upload " + u.id + " is incomplete (" + std::to_string(u.committed) + " of " +
                                       std::to_string(u.total_size) + " bytes, not finished)");
      j.set_upload_id(u.id);
      j.set_input(u.file_name);
      content = UploadIdentity(u);
      break;
    }
    case v1::SubmitJobRequest::kServerPath: {
      SYMSCAN_RETURN_IF_ERROR(CheckText("server_path", req.server_path()));
      SYMSCAN_RETURN_IF_ERROR(CheckScanExtension("server_path", req.server_path()));
      SYMSCAN_ASSIGN_OR_RETURN(std::string resolved, ResolveUnderRoot(options_.data_root, req.server_path()));
      j.set_server_path(req.server_path());
      j.set_input(req.server_path());
      content = "path:" + resolved;
      break;
    }
    default:
      return InvalidArgumentError("input: set upload_id or server_path");
  }
  SYMSCAN_ASSIGN_OR_RETURN(const JobSpec spec,
                           ToJobSpec(req.kind(), req.parameters(), options_.per_job_threads, options_.max_points));
  // The job records the parameters as they will run: the thread count after the server's cap.
  v1::Parameters effective = req.parameters();
  effective.set_threads(spec.detect.features.threads);
  j.set_id(NewId("j-"));
  j.set_kind(req.kind());
  j.set_priority(req.priority());
  *j.mutable_parameters() = effective;
  j.set_create_time_ms(NowMs());
  j.set_idempotency_key(req.idempotency_key());
  SYMSCAN_ASSIGN_OR_RETURN(CreateJobResult created, store_.CreateJob(std::move(j), options_.max_queued));
  job = std::move(created.job);
  if (created.created) {
    spdlog::info("job={} event=queued kind={} input={} priority={}", job.id(), v1::JobKind_Name(job.kind()),
                 LogValue(job.input()), job.priority());
    v1::JobEvent e;
    e.set_time_ms(NowMs());
    e.set_queued(v1::JOB_STATE_QUEUED);
    events_.Publish(job.id(), e);
    runner_.Notify();
  } else {
    // The key names one request: its input's content (an upload's sha256, so a retry that
    // uploaded the same bytes again under another id is the same request), kind, priority and
    // effective parameters. Reusing it for a different one is refused, not merged.
    std::string job_content;
    if (!job.upload_id().empty()) {
      auto first = store_.GetUpload(job.upload_id());
      if (first.ok()) job_content = UploadIdentity(*first);
      else job_content = job.upload_id() == req.upload_id() ? content : "upload:" + job.upload_id();
    } else {
      auto first = ResolveUnderRoot(options_.data_root, job.server_path());
      job_content = first.ok() ? "path:" + *first : "path?" + job.server_path();
    }
    // The thread count is left out: it changes no result (same seed, same output for any
    // thread count), and its cap differs from replica to replica.
    v1::Parameters asked = req.parameters(), stored = job.parameters();
    asked.clear_threads();
    stored.clear_threads();
    const bool same = job_content == content && job.kind() == req.kind() && job.priority() == req.priority() &&
                      stored.SerializeAsString() == asked.SerializeAsString();
    if (!same)
      return FailedPreconditionError("idempotency_key " + LogValue(req.idempotency_key()) +
                                     " was used for a different request (job " + job.id() + ")");
    spdlog::info("job={} event=resubmitted idempotency_key={}", job.id(), LogValue(job.idempotency_key()));
  }
  return Status::Ok();
}

grpc::ServerUnaryReactor* SymscanService::SubmitJob(grpc::CallbackServerContext* ctx, const v1::SubmitJobRequest* request,
                                                    v1::Job* response) {
  return Unary(ctx, [this, request, response] { return DoSubmit(*request, *response); });
}

grpc::ServerUnaryReactor* SymscanService::GetJob(grpc::CallbackServerContext* ctx, const v1::GetJobRequest* request,
                                                 v1::Job* response) {
  return Unary(ctx, [this, request, response]() -> Status {
    SYMSCAN_RETURN_IF_ERROR(CheckId("id", request->id()));
    SYMSCAN_ASSIGN_OR_RETURN(*response, store_.GetJob(request->id()));
    OverlayLiveProgress(*response);
    return Status::Ok();
  });
}

grpc::ServerUnaryReactor* SymscanService::ListJobs(grpc::CallbackServerContext* ctx, const v1::ListJobsRequest* request,
                                                   v1::ListJobsResponse* response) {
  return Unary(ctx, [this, request, response]() -> Status {
    const int size = request->page_size() == 0 ? 50 : request->page_size();
    if (size < 0 || size > 1000) return InvalidArgumentError("page_size must be in [0, 1000] (0 = 50)");
    SYMSCAN_ASSIGN_OR_RETURN(JobPage page, store_.ListJobs(request->state(), size, request->page_token()));
    for (auto& j : page.jobs) {
      OverlayLiveProgress(j);
      *response->add_jobs() = std::move(j);
    }
    response->set_next_page_token(page.next_page_token);
    return Status::Ok();
  });
}

grpc::ServerUnaryReactor* SymscanService::CancelJob(grpc::CallbackServerContext* ctx, const v1::CancelJobRequest* request,
                                                    v1::Job* response) {
  return Unary(ctx, [this, request, response]() -> Status {
    SYMSCAN_RETURN_IF_ERROR(CheckId("id", request->id()));
    SYMSCAN_ASSIGN_OR_RETURN(*response, store_.CancelJob(request->id(), NowMs()));
    spdlog::info("job={} event=cancel_requested state={}", response->id(), v1::JobState_Name(response->state()));
    if (response->state() == v1::JOB_STATE_CANCELLED) {
      v1::JobEvent e;
      e.set_time_ms(NowMs());
      e.mutable_finished()->set_state(v1::JOB_STATE_CANCELLED);
      *e.mutable_finished()->mutable_error() = response->error();
      events_.Publish(response->id(), e);
    } else {
      runner_.Cancel(response->id());
    }
    return Status::Ok();
  });
}

grpc::ServerUnaryReactor* SymscanService::DeleteJob(grpc::CallbackServerContext* ctx, const v1::DeleteJobRequest* request,
                                                    v1::DeleteJobResponse*) {
  return Unary(ctx, [this, request]() -> Status {
    SYMSCAN_RETURN_IF_ERROR(CheckId("id", request->id()));
    SYMSCAN_RETURN_IF_ERROR(store_.DeleteJob(request->id()));
    runner_.RemoveResult(request->id());
    spdlog::info("job={} event=deleted", request->id());
    return Status::Ok();
  });
}

grpc::ServerWriteReactor<v1::JobEvent>* SymscanService::WatchJob(grpc::CallbackServerContext* ctx,
                                                                 const v1::WatchJobRequest* request) {
  grpc::Status initial = Authorize(ctx);
  if (initial.ok()) initial = ToGrpcStatus(CheckId("id", request->id()));
  return new WatchReactor(*this, request->id(), initial);
}

grpc::ServerWriteReactor<v1::ResultChunk>* SymscanService::StreamResults(grpc::CallbackServerContext* ctx,
                                                                         const v1::StreamResultsRequest* request) {
  grpc::Status initial = Authorize(ctx);
  // `id`, or the deprecated `job_id` of older clients: reading it here is the one place the
  // alias is still honoured, so its deprecation warning is silenced for these lines only.
  v1::StreamResultsRequest normalized = *request;
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
  if (normalized.id().empty()) normalized.set_id(request->job_id());
  normalized.clear_job_id();
#pragma GCC diagnostic pop
  if (initial.ok()) initial = ToGrpcStatus(CheckId("id", normalized.id()));
  return new ResultsReactor(*this, normalized, initial);
}

void SymscanService::CloseStreams() {
  closing_ = true;
  events_.CloseAll();
}

void SymscanService::OverlayLiveProgress(v1::Job& job) const {
  if (job.state() != v1::JOB_STATE_RUNNING) return;
  std::string stage;
  int percent = 0;
  if (!runner_.LiveProgress(job.id(), stage, percent)) return;
  job.set_stage(stage);
  job.set_percent(percent);
}

}  // namespace symscan::server
