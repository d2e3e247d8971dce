// JobRunner::RunTiled: a tiled detect job (parameters.tile_size) on the service. The parent
// job reads the scan, plans the tiles at the whole scan's eps_res (run_tiled_job.h) and submits
// one child job per tile (idempotency key "<parent>/tile/<index>", so a later attempt of the
// parent finds the children an earlier one submitted, finished or not). Any replica's worker
// may claim a child; the parent's own worker claims queued children too (JobStore::ClaimJob)
// and runs them in place, so a tiled job finishes even when every worker of the farm holds a
// parent. Once every child succeeded, the parent merges their published results.
//
// The parent reports the children's progress as stage "tiles": percent = tiles finished, plus
// the running tiles' own percents. A failed child fails the parent (naming the tile); a
// cancelled parent cancels its children. A parent that is stopped for shutdown or that lost its
// lease leaves its children alone: they finish and the next attempt merges them.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <limits>
#include <thread>

#include <spdlog/spdlog.h>

#include "engine/pipeline/run_tiled_job.h"
#include "server/convert/parameters.h"
#include "server/convert/status.h"
#include "server/jobs/ids.h"
#include "server/jobs/job_runner.h"
#include "server/logging/log_value.h"

namespace symscan::server {
namespace {

std::int64_t Now() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

StatusCode FromRpcCode(int code) {
  for (StatusCode c : {StatusCode::kCancelled, StatusCode::kInvalidArgument, StatusCode::kNotFound, StatusCode::kResourceExhausted,
                       StatusCode::kFailedPrecondition, StatusCode::kAborted, StatusCode::kUnimplemented, StatusCode::kInternal,
                       StatusCode::kUnavailable, StatusCode::kDataLoss})
    if (static_cast<int>(c) == code) return c;
  return StatusCode::kInternal;
}

bool Finished(v1::JobState s) {
  return s == v1::JOB_STATE_SUCCEEDED || s == v1::JOB_STATE_FAILED || s == v1::JOB_STATE_CANCELLED;
}

}  // namespace

StatusOr<std::vector<std::string>> JobRunner::SubmitTiles(const v1::Job& parent, const TiledJobPlan& plan) {
  std::vector<std::string> ids;
  for (const Tile& tile : plan.plan.tiles) {
    v1::Job c;
    c.set_id(NewId("j-"));
    c.set_kind(v1::JOB_KIND_DETECT);
    c.set_state(v1::JOB_STATE_QUEUED);
    // Tiles first: a farm finishes the tiled jobs it started before it starts new ones.
    c.set_priority(parent.priority() < std::numeric_limits<int>::max() ? parent.priority() + 1 : parent.priority());
    *c.mutable_parameters() = parent.parameters();
    c.mutable_parameters()->clear_tile_size();
    c.mutable_parameters()->clear_tile_overlap();
    c.mutable_parameters()->set_epsilon_res(plan.epsilon_res.value);
    *c.mutable_parameters()->mutable_tile() = ToProtoTile(tile);
    c.set_input(parent.input());
    c.set_upload_id(parent.upload_id());
    c.set_server_path(parent.server_path());
    c.set_idempotency_key(parent.id() + "/tile/" + std::to_string(tile.index));
    c.set_parent_id(parent.id());
    c.set_create_time_ms(Now());
    // The queue bound is for clients; a planned tile is part of a job already accepted.
    SYMSCAN_ASSIGN_OR_RETURN(CreateJobResult created, store_.CreateJob(std::move(c), std::numeric_limits<std::size_t>::max()));
    if (!created.created) {
      // Submitted by an earlier attempt of this job: it must be this plan's tile.
      auto had = FromProtoTile(created.job.parameters().tile());
      if (!had.ok() || had->min != tile.min || had->max != tile.max || had->core_min != tile.core_min ||
          had->core_max != tile.core_max || created.job.parameters().epsilon_res() != plan.epsilon_res.value)
        return FailedPreconditionError("tile " + std::to_string(tile.index) + " (job " + created.job.id() +
                                       ") was planned differently by an earlier attempt of this job; submit the tiled job again");
    }
    ids.push_back(created.job.id());
  }
  Notify();
  return ids;
}

Status JobRunner::AwaitTiles(const v1::Job& parent, const std::vector<std::string>& ids, Progress& progress) {
  progress.start("tiles");
  const std::size_t n = ids.size();
  std::vector<v1::Job> jobs(n);
  int shown = 0;
  for (;;) {
    // First: a tile stopped because this job was cancelled is not a failed tile.
    if (progress.was_interrupted(shown)) {
      // Cancelled by a client: the tiles go too. Stopped for shutdown or a lost lease: they
      // stay, for the next attempt.
      auto now = store_.GetJob(parent.id());
      if (now.ok() && now->cancel_requested()) CancelTiles(ids);
      return CancelledError("tiled job stopped");
    }
    std::size_t done = 0;
    double partial = 0;
    for (std::size_t k = 0; k < n; ++k) {
      if (jobs[k].state() == v1::JOB_STATE_SUCCEEDED) {
        ++done;
        continue;
      }
      auto got = store_.GetJob(ids[k]);
      if (!got.ok() && got.status().code() == StatusCode::kUnavailable) {
        // The store is briefly unreachable: the tiles go on; ask again (the lease fences this
        // attempt if it lasts).
        spdlog::warn("event=tile_poll_failed tile_job={} error={}", ids[k], LogValue(got.status().ToString()));
        break;
      }
      if (!got.ok() && got.status().code() == StatusCode::kNotFound) {
        CancelTiles(ids);
        return FailedPreconditionError("tile " + std::to_string(k) + " (job " + ids[k] +
                                       ") no longer exists (deleted, or expired by retention); submit the tiled job again");
      }
      if (!got.ok()) {
        CancelTiles(ids);
        return got.status();
      }
      jobs[k] = std::move(got).value();
      const v1::Job& c = jobs[k];
      if (c.state() == v1::JOB_STATE_SUCCEEDED) {
        ++done;
      } else if (c.state() == v1::JOB_STATE_FAILED || c.state() == v1::JOB_STATE_CANCELLED) {
        // A tile cancelled because this job was (on another replica, before this one heard of
        // it) ends this job as cancelled, not failed.
        if (auto now = store_.GetJob(parent.id()); now.ok() && now->cancel_requested() && c.state() == v1::JOB_STATE_CANCELLED) {
          CancelTiles(ids);
          return CancelledError("tiled job cancelled");
        }
        CancelTiles(ids);
        const StatusCode code = FromRpcCode(c.error().code());
        return Status(code == StatusCode::kCancelled ? StatusCode::kAborted : code,
                      "tile " + std::to_string(k) + " (job " + c.id() + ") " + (c.state() == v1::JOB_STATE_FAILED ? "failed" : "was cancelled") +
                          ": " + c.error().message());
      } else if (c.state() == v1::JOB_STATE_RUNNING) {
        std::string stage;
        int percent = 0;
        if (LiveProgress(c.id(), stage, percent) || (percent = c.percent(), true)) partial += percent / 100.0 * 0.9;
      }
    }
    shown = static_cast<int>(100.0 * (static_cast<double>(done) + partial) / static_cast<double>(n));
    (void)progress.was_interrupted(shown);
    if (done == n) break;
    // Help: run a queued tile here.
    bool helped = false;
    for (std::size_t k = 0; k < n && !helped; ++k) {
      if (jobs[k].state() != v1::JOB_STATE_QUEUED || !claiming_) continue;
      {
        std::lock_guard lock(mu_);
        ++claims_in_flight_;
      }
      auto claimed = store_.ClaimJob(ids[k], Now(), LeaseOptions{options_.replica_id, options_.lease_ms});
      if (claimed.ok() && claimed->has_value()) {
        spdlog::info("event=tile_run_here tile={} job={}", k, ids[k]);
        RunOne(std::move(**claimed));
        helped = true;
      } else {
        std::lock_guard lock(mu_);
        --claims_in_flight_;
      }
    }
    // One poll of every unfinished tile per round: rounds slow down for jobs of many tiles.
    if (!helped) std::this_thread::sleep_for(std::chrono::milliseconds(std::clamp<std::size_t>(5 * (n - done), 250, 5000)));
  }
  progress.end();
  return Status::Ok();
}

void JobRunner::CancelTiles(const std::vector<std::string>& ids) {
  for (const std::string& id : ids) {
    auto j = store_.GetJob(id);
    if (!j.ok() || Finished(j->state())) continue;
    if (auto c = store_.CancelJob(id, Now()); !c.ok())
      spdlog::warn("event=tile_cancel_failed tile_job={} error={}", id, LogValue(c.status().ToString()));
    Cancel(id);
  }
}

StatusOr<JobOutcome> JobRunner::RunTiled(const v1::Job& job, const JobSpec& spec, const std::string& input,
                                         const std::string& out_dir, Progress& progress) {
  progress.start("read");
  SYMSCAN_ASSIGN_OR_RETURN(JobInput in, ReadJobInput(input, spec));
  progress.end();
  SYMSCAN_ASSIGN_OR_RETURN(const TiledJobPlan plan, PrepareTiledJob(in.scan, spec));
  SYMSCAN_ASSIGN_OR_RETURN(const std::vector<std::string> ids, SubmitTiles(job, plan));
  spdlog::info("event=tiles_submitted tiles={} grid={}x{}x{} overlap={:.4g}", ids.size(), plan.plan.grid.x(), plan.plan.grid.y(),
               plan.plan.grid.z(), plan.plan.overlap);
  // The whole scan is not needed while the tiles run (possibly for long): read it again after.
  in.scan = ScanData();
  SYMSCAN_RETURN_IF_ERROR(AwaitTiles(job, ids, progress));
  std::vector<std::string> dirs;
  for (const std::string& id : ids) {
    SYMSCAN_ASSIGN_OR_RETURN(v1::Job c, store_.GetJob(id));
    SYMSCAN_ASSIGN_OR_RETURN(std::string dir, LocalResultDir(c));
    dirs.push_back(dir + "/out");
  }
  SYMSCAN_ASSIGN_OR_RETURN(JobInput again, ReadJobInput(input, spec));
  again.info = std::move(in.info);
  return MergeTiledJob(std::move(again.scan), spec, plan, dirs, out_dir, std::move(again.info), progress);
}

}  // namespace symscan::server
