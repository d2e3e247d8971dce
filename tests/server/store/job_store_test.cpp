// The JobStore contract, run against every store: SQLite on a real file and PostgreSQL on a
// real server (a fresh database per test; see tests/support/test_postgres.h). Claims,
// priorities, idempotency, paging, cancel, leases and fencing, recovery, durability across
// reopening, uploads.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "server/store/postgres_job_store.h"
#include "server/store/sqlite_job_store.h"
#include "tests/support/test_postgres.h"

namespace symscan::server {
namespace {

const LeaseOptions kLease{"replica-a", 1000};

class JobStoreTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (GetParam() == "postgresql") {
      std::string why;
      pg_ = testing::TestPostgres::Create(why);
      if (!pg_) {
        if (testing::PostgresRequired()) FAIL() << why;
        GTEST_SKIP() << why;
      }
    } else {
      dir_ = std::filesystem::temp_directory_path() /
             ("symscan_store_" + std::to_string(::getpid()) + "_" +
              std::to_string(reinterpret_cast<std::uintptr_t>(this)));
      std::filesystem::remove_all(dir_);
      std::filesystem::create_directories(dir_);
    }
    Reopen();
    UploadRecord u;  // the upload NewJob's jobs read
    u.id = "u-1";
    u.file_name = "scan.ply";
    ASSERT_TRUE(store_->CreateUpload(u).ok());
  }
  void TearDown() override {
    store_.reset();
    pg_.reset();
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  StatusOr<std::unique_ptr<JobStore>> OpenAnother() {
    if (pg_) {
      PostgresStoreOptions o;
      o.url = pg_->url();
      o.pool_size = 4;
      SYMSCAN_ASSIGN_OR_RETURN(auto s, PostgresJobStore::Open(o));
      return std::unique_ptr<JobStore>(std::move(s));
    }
    SYMSCAN_ASSIGN_OR_RETURN(auto s, SqliteJobStore::Open((dir_ / "jobs.db").string()));
    return std::unique_ptr<JobStore>(std::move(s));
  }
  void Reopen() {
    store_.reset();
    auto s = OpenAnother();
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    store_ = std::move(s).value();
  }
  v1::Job NewJob(const std::string& id, int priority = 0, const std::string& key = "") {
    v1::Job j;
    j.set_id(id);
    j.set_priority(priority);
    j.set_idempotency_key(key);
    j.set_upload_id("u-1");
    j.set_create_time_ms(1000);
    return j;
  }
  // Claims the next job at `now`; fails the test if there is none.
  v1::Job Claim(std::int64_t now, const LeaseOptions& lease = kLease) {
    auto j = store_->ClaimNextJob(now, lease);
    EXPECT_TRUE(j.ok()) << j.status().ToString();
    EXPECT_TRUE(j.ok() && j->has_value());
    return j.ok() && j->has_value() ? **j : v1::Job();
  }
  std::filesystem::path dir_;
  std::unique_ptr<testing::TestPostgres> pg_;
  std::unique_ptr<JobStore> store_;
};

TEST_P(JobStoreTest, ClaimsHighestPriorityThenOldest) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a", 0), 10).ok());
  ASSERT_TRUE(store_->CreateJob(NewJob("b", 5), 10).ok());
  ASSERT_TRUE(store_->CreateJob(NewJob("c", 5), 10).ok());
  std::vector<std::string> order;
  for (int i = 0; i < 4; ++i) {
    auto j = store_->ClaimNextJob(2000, kLease);
    ASSERT_TRUE(j.ok()) << j.status().ToString();
    if (!j->has_value()) break;
    EXPECT_EQ((*j)->state(), v1::JOB_STATE_RUNNING);
    EXPECT_EQ((*j)->attempts(), 1);
    EXPECT_EQ((*j)->start_time_ms(), 2000);
    order.push_back((*j)->id());
  }
  EXPECT_EQ(order, (std::vector<std::string>{"b", "c", "a"}));
}

TEST_P(JobStoreTest, ClaimJobClaimsThatJobOnlyWhileItIsQueued) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a", 5), 10).ok());
  ASSERT_TRUE(store_->CreateJob(NewJob("tile", 0), 10).ok());
  // The named job, not the queue's head.
  auto j = store_->ClaimJob("tile", 2000, kLease);
  ASSERT_TRUE(j.ok()) << j.status().ToString();
  ASSERT_TRUE(j->has_value());
  EXPECT_EQ((*j)->id(), "tile");
  EXPECT_EQ((*j)->state(), v1::JOB_STATE_RUNNING);
  EXPECT_EQ((*j)->attempts(), 1);
  // Running (or gone): nothing to claim.
  auto again = store_->ClaimJob("tile", 2001, kLease);
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->has_value());
  auto missing = store_->ClaimJob("nope", 2001, kLease);
  ASSERT_TRUE(missing.ok());
  EXPECT_FALSE(missing->has_value());
  // The lease is the one ClaimNextJob gives: renewable by its attempt only.
  EXPECT_TRUE(store_->RenewLease("tile", 1, 2002, 1000).ok());
  EXPECT_EQ(store_->RenewLease("tile", 2, 2002, 1000).status().code(), StatusCode::kAborted);
  EXPECT_EQ(Claim(2003).id(), "a");
}

TEST_P(JobStoreTest, IdempotencyKeyReturnsTheSameJob) {
  auto first = store_->CreateJob(NewJob("a", 0, "key-1"), 10);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_TRUE(first->created);
  auto again = store_->CreateJob(NewJob("b", 0, "key-1"), 10);
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->created);
  EXPECT_EQ(again->job.id(), "a");
  // Jobs without a key never collide.
  EXPECT_TRUE(store_->CreateJob(NewJob("c"), 10)->created);
  EXPECT_TRUE(store_->CreateJob(NewJob("d"), 10)->created);
}

TEST_P(JobStoreTest, AJobWhoseUploadIsGoneIsRefused) {
  v1::Job j = NewJob("a");
  j.set_upload_id("u-expired");
  EXPECT_EQ(store_->CreateJob(j, 10).status().code(), StatusCode::kFailedPrecondition);
  j.set_upload_id("");
  j.set_server_path("scans/a.ply");
  EXPECT_TRUE(store_->CreateJob(j, 10).ok());
}

TEST_P(JobStoreTest, FullQueueIsResourceExhausted) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a"), 2).ok());
  ASSERT_TRUE(store_->CreateJob(NewJob("b"), 2).ok());
  auto c = store_->CreateJob(NewJob("c"), 2);
  EXPECT_EQ(c.status().code(), StatusCode::kResourceExhausted);
  // A claimed job no longer counts against the bound.
  Claim(1);
  EXPECT_TRUE(store_->CreateJob(NewJob("c"), 2).ok());
}

TEST_P(JobStoreTest, CancelQueuedIsImmediateCancelRunningIsRequested) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a"), 10).ok());
  ASSERT_TRUE(store_->CreateJob(NewJob("b"), 10).ok());
  const v1::Job a_run = Claim(1);
  auto b = store_->CancelJob("b", 5);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->state(), v1::JOB_STATE_CANCELLED);
  auto a = store_->CancelJob("a", 5);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->state(), v1::JOB_STATE_RUNNING);
  EXPECT_TRUE(a->cancel_requested());
  // The worker learns of it when it renews its lease.
  auto renewed = store_->RenewLease("a", a_run.attempts(), 6, 1000);
  ASSERT_TRUE(renewed.ok()) << renewed.status().ToString();
  EXPECT_TRUE(renewed->cancel_requested);
  EXPECT_EQ(store_->CancelJob("b", 6).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(store_->CancelJob("zzz", 6).status().code(), StatusCode::kNotFound);
}

TEST_P(JobStoreTest, AnExpiredLeaseIsRequeuedAndItsOldAttemptIsFenced) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a"), 10).ok());
  const v1::Job first = Claim(1000, LeaseOptions{"replica-a", 500});
  ASSERT_EQ(first.attempts(), 1);
  // Renewed in time: nothing expires.
  ASSERT_TRUE(store_->RenewLease("a", 1, 1400, 500).ok());
  EXPECT_TRUE(store_->RequeueExpiredLeases(1800)->requeued.empty());
  // Not renewed: after 1900 the lease has expired and any replica requeues the job.
  auto expired = store_->RequeueExpiredLeases(1901);
  ASSERT_TRUE(expired.ok()) << expired.status().ToString();
  EXPECT_EQ(expired->requeued, std::vector<std::string>{"a"});
  EXPECT_EQ(store_->GetJob("a")->state(), v1::JOB_STATE_QUEUED);
  // The stalled attempt 1 wakes up: every write of it is refused while the job is queued ...
  EXPECT_EQ(store_->UpdateProgress("a", 1, "x", 50).code(), StatusCode::kFailedPrecondition);
  const v1::Job second = Claim(2000, LeaseOptions{"replica-b", 500});
  EXPECT_EQ(second.attempts(), 2);
  // ... and after another replica claimed it again: ABORTED, the fencing token is stale.
  EXPECT_EQ(store_->RenewLease("a", 1, 2001, 500).status().code(), StatusCode::kAborted);
  EXPECT_EQ(store_->UpdateProgress("a", 1, "x", 50).code(), StatusCode::kAborted);
  EXPECT_EQ(store_->FinishJob("a", 1, v1::JOB_STATE_SUCCEEDED, v1::JobError(), 2002).status().code(), StatusCode::kAborted);
  EXPECT_EQ(store_->RequeueJob("a", 1).code(), StatusCode::kAborted);
  EXPECT_EQ(store_->GetJob("a")->state(), v1::JOB_STATE_RUNNING);
  // The current attempt publishes.
  ASSERT_TRUE(store_->UpdateProgress("a", 2, "read", 40).ok());
  auto done = store_->FinishJob("a", 2, v1::JOB_STATE_SUCCEEDED, v1::JobError(), 2100);
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_EQ(done->attempts(), 2);
  EXPECT_EQ(done->stage(), "read");
  EXPECT_EQ(done->percent(), 100);
  EXPECT_TRUE(store_->RequeueExpiredLeases(100000)->requeued.empty());
}

TEST_P(JobStoreTest, AnExpiredLeaseWithACancelRequestEndsCancelled) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a"), 10).ok());
  Claim(0, LeaseOptions{"replica-a", 100});
  ASSERT_TRUE(store_->CancelJob("a", 50).ok());
  auto expired = store_->RequeueExpiredLeases(200);
  ASSERT_TRUE(expired.ok());
  EXPECT_TRUE(expired->requeued.empty());
  EXPECT_EQ(expired->cancelled, std::vector<std::string>{"a"});
  auto a = store_->GetJob("a");
  EXPECT_EQ(a->state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(a->end_time_ms(), 200);
}

TEST_P(JobStoreTest, RunningJobsSurviveAReopenAndTheirReplicaRecoversThem) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a"), 10).ok());
  ASSERT_TRUE(store_->CreateJob(NewJob("b"), 10).ok());
  ASSERT_TRUE(store_->CreateJob(NewJob("c"), 10).ok());
  Claim(1, LeaseOptions{"replica-a", 1'000'000});
  Claim(1, LeaseOptions{"replica-a", 1'000'000});
  Claim(1, LeaseOptions{"replica-b", 1'000'000});
  ASSERT_TRUE(store_->CancelJob("b", 2).ok());  // cancel requested while running
  Reopen();                                     // replica-a "died" and starts again
  auto rec = store_->RecoverInterruptedJobs("replica-a", 3);
  ASSERT_TRUE(rec.ok()) << rec.status().ToString();
  EXPECT_EQ(store_->GetJob("a")->state(), v1::JOB_STATE_QUEUED);
  EXPECT_EQ(store_->GetJob("b")->state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(rec->cancelled, std::vector<std::string>{"b"});
  if (store_->shared()) {
    // replica-b's job holds a live lease on a shared store: it is not replica-a's to recover.
    EXPECT_EQ(rec->requeued, std::vector<std::string>{"a"});
    EXPECT_EQ(store_->GetJob("c")->state(), v1::JOB_STATE_RUNNING);
  } else {
    // One process per SQLite file: every RUNNING job was this process's.
    EXPECT_EQ(rec->requeued, (std::vector<std::string>{"a", "c"}));
  }
  auto again = store_->ClaimNextJob(4, kLease);
  ASSERT_TRUE(again.ok() && again->has_value());
  EXPECT_EQ((*again)->attempts(), 2);
}

TEST_P(JobStoreTest, FinishOnlyFromRunningAndDeleteNotWhileRunning) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a"), 10).ok());
  v1::JobError none;
  EXPECT_EQ(store_->FinishJob("a", 0, v1::JOB_STATE_SUCCEEDED, none, 1).status().code(), StatusCode::kFailedPrecondition);
  const v1::Job run = Claim(1);
  EXPECT_EQ(store_->FinishJob("a", run.attempts(), v1::JOB_STATE_RUNNING, none, 1).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->DeleteJob("a").code(), StatusCode::kFailedPrecondition);
  auto done = store_->FinishJob("a", run.attempts(), v1::JOB_STATE_SUCCEEDED, none, 7);
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->end_time_ms(), 7);
  EXPECT_EQ(done->percent(), 100);
  EXPECT_EQ(*store_->ListFinishedBefore(8), std::vector<std::string>{"a"});
  EXPECT_TRUE(store_->ListFinishedBefore(7)->empty());
  EXPECT_TRUE(store_->DeleteJob("a").ok());
  EXPECT_EQ(store_->GetJob("a").status().code(), StatusCode::kNotFound);
}

TEST_P(JobStoreTest, AFailedJobKeepsItsError) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a"), 10).ok());
  const v1::Job run = Claim(1);
  v1::JobError e;
  e.set_code(3);
  e.set_message("scan.ply: line 7: \"nan\" is not a coordinate");
  auto failed = store_->FinishJob("a", run.attempts(), v1::JOB_STATE_FAILED, e, 9);
  ASSERT_TRUE(failed.ok());
  Reopen();
  auto back = store_->GetJob("a");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(back->error().message(), e.message());
  EXPECT_EQ(*store_->CountJobs(v1::JOB_STATE_FAILED), 1u);
}

TEST_P(JobStoreTest, ListPagesThroughEveryJobOnce) {
  for (int i = 0; i < 7; ++i) ASSERT_TRUE(store_->CreateJob(NewJob("j" + std::to_string(i)), 100).ok());
  Claim(1);
  std::vector<std::string> seen;
  std::string token;
  do {
    auto page = store_->ListJobs(v1::JOB_STATE_UNSPECIFIED, 3, token);
    ASSERT_TRUE(page.ok()) << page.status().ToString();
    EXPECT_LE(page->jobs.size(), 3u);
    for (const auto& j : page->jobs) seen.push_back(j.id());
    token = page->next_page_token;
  } while (!token.empty());
  EXPECT_EQ(seen.size(), 7u);
  EXPECT_EQ(seen.front(), "j0");
  EXPECT_EQ(store_->ListJobs(v1::JOB_STATE_RUNNING, 10, "")->jobs.size(), 1u);
  EXPECT_EQ(store_->ListJobs(v1::JOB_STATE_QUEUED, 10, "")->jobs.size(), 6u);
  EXPECT_EQ(store_->ListJobs(v1::JOB_STATE_QUEUED, 10, "garbage").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->ListJobs(v1::JOB_STATE_QUEUED, 0, "").status().code(), StatusCode::kInvalidArgument);
}

TEST_P(JobStoreTest, UploadOffsetsAreDurable) {
  UploadRecord u;
  u.id = "u-x";
  u.file_name = "scan.ply";
  u.total_size = 100;
  ASSERT_TRUE(store_->CreateUpload(u).ok());
  ASSERT_TRUE(store_->SetUploadCommitted("u-x", 60).ok());
  Reopen();
  auto back = store_->GetUpload("u-x");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->committed, 60u);
  EXPECT_EQ(back->total_size, 100u);
  EXPECT_EQ(back->file_name, "scan.ply");
  EXPECT_FALSE(back->complete);
  ASSERT_TRUE(store_->CompleteUpload("u-x", "abc").ok());
  EXPECT_TRUE(store_->GetUpload("u-x")->complete);
  EXPECT_EQ(store_->GetUpload("u-x")->sha256, "abc");
  EXPECT_EQ(store_->SetUploadCommitted("u-x", 70).code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(store_->GetUpload("nope").status().code(), StatusCode::kNotFound);
  EXPECT_FALSE(store_->CreateUpload(u).ok());  // the id exists
}

TEST_P(JobStoreTest, UploadsInUseByAQueuedOrRunningJobAreNotExpired) {
  for (const char* id : {"u-used", "u-free", "u-young"}) {
    UploadRecord u;
    u.id = id;
    u.file_name = "scan.ply";
    u.create_time_ms = std::string(id) == "u-young" ? 5000 : 100;
    ASSERT_TRUE(store_->CreateUpload(u).ok());
  }
  v1::Job j = NewJob("a");
  j.set_upload_id("u-used");
  ASSERT_TRUE(store_->CreateJob(j, 10).ok());
  EXPECT_EQ(store_->ListUploadsBefore(1000)->size(), 3u);  // with SetUp's u-1
  EXPECT_FALSE(*store_->DeleteUploadIfUnused("u-used", 1000));
  EXPECT_TRUE(*store_->DeleteUploadIfUnused("u-free", 1000));
  EXPECT_FALSE(*store_->DeleteUploadIfUnused("u-young", 1000));
  // Once its job has finished, the upload may go.
  const v1::Job run = Claim(1);
  ASSERT_TRUE(store_->FinishJob("a", run.attempts(), v1::JOB_STATE_SUCCEEDED, v1::JobError(), 2).ok());
  EXPECT_TRUE(*store_->DeleteUploadIfUnused("u-used", 1000));
  EXPECT_EQ(store_->GetUpload("u-used").status().code(), StatusCode::kNotFound);
}

INSTANTIATE_TEST_SUITE_P(Stores, JobStoreTest, ::testing::Values("sqlite", "postgresql"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

}  // namespace
}  // namespace symscan::server
