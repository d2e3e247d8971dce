// SqliteJobStore on a real SQLite file: claims, priorities, idempotency, paging, cancel and
// recovery semantics, and durability across reopening the file.
#include "server/store/sqlite_job_store.h"

#include <gtest/gtest.h>

#include <sqlite3.h>

#include <filesystem>

namespace symscan::server {
namespace {

class SqliteJobStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("symscan_store_" + std::to_string(::getpid()) + "_" +
                                                     ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    Reopen();
  }
  void TearDown() override {
    store_.reset();
    std::filesystem::remove_all(dir_);
  }
  void Reopen() {
    store_.reset();
    auto s = SqliteJobStore::Open((dir_ / "jobs.db").string());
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
  std::filesystem::path dir_;
  std::unique_ptr<SqliteJobStore> store_;
};

TEST_F(SqliteJobStoreTest, ClaimsHighestPriorityThenOldest) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a", 0), 10).ok());
  ASSERT_TRUE(store_->CreateJob(NewJob("b", 5), 10).ok());
  ASSERT_TRUE(store_->CreateJob(NewJob("c", 5), 10).ok());
  std::vector<std::string> order;
  for (int i = 0; i < 4; ++i) {
    auto j = store_->ClaimNextJob(2000);
    ASSERT_TRUE(j.ok());
    if (!j->has_value()) break;
    EXPECT_EQ((*j)->state(), v1::JOB_STATE_RUNNING);
    EXPECT_EQ((*j)->attempts(), 1);
    order.push_back((*j)->id());
  }
  EXPECT_EQ(order, (std::vector<std::string>{"b", "c", "a"}));
}

TEST_F(SqliteJobStoreTest, IdempotencyKeyReturnsTheSameJob) {
  auto first = store_->CreateJob(NewJob("a", 0, "key-1"), 10);
  ASSERT_TRUE(first.ok());
  EXPECT_TRUE(first->created);
  auto again = store_->CreateJob(NewJob("b", 0, "key-1"), 10);
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->created);
  EXPECT_EQ(again->job.id(), "a");
  // Jobs without a key never collide.
  EXPECT_TRUE(store_->CreateJob(NewJob("c"), 10)->created);
  EXPECT_TRUE(store_->CreateJob(NewJob("d"), 10)->created);
}

TEST_F(SqliteJobStoreTest, FullQueueIsResourceExhausted) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a"), 2).ok());
  ASSERT_TRUE(store_->CreateJob(NewJob("b"), 2).ok());
  auto c = store_->CreateJob(NewJob("c"), 2);
  EXPECT_EQ(c.status().code(), StatusCode::kResourceExhausted);
  // A claimed job no longer counts against the bound.
  ASSERT_TRUE(store_->ClaimNextJob(1).ok());
  EXPECT_TRUE(store_->CreateJob(NewJob("c"), 2).ok());
}

TEST_F(SqliteJobStoreTest, CancelQueuedIsImmediateCancelRunningIsRequested) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a"), 10).ok());
  ASSERT_TRUE(store_->CreateJob(NewJob("b"), 10).ok());
  ASSERT_TRUE(store_->ClaimNextJob(1).ok());  // a runs
  auto b = store_->CancelJob("b", 5);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->state(), v1::JOB_STATE_CANCELLED);
  auto a = store_->CancelJob("a", 5);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->state(), v1::JOB_STATE_RUNNING);
  EXPECT_TRUE(a->cancel_requested());
  EXPECT_EQ(store_->CancelJob("b", 6).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(store_->CancelJob("zzz", 6).status().code(), StatusCode::kNotFound);
}

TEST_F(SqliteJobStoreTest, RunningJobsSurviveAReopenAndAreRecovered) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a"), 10).ok());
  ASSERT_TRUE(store_->CreateJob(NewJob("b"), 10).ok());
  ASSERT_TRUE(store_->ClaimNextJob(1).ok());
  ASSERT_TRUE(store_->ClaimNextJob(1).ok());
  ASSERT_TRUE(store_->CancelJob("b", 2).ok());  // cancel requested while running
  Reopen();                                     // the process "died"
  auto rec = store_->RecoverInterruptedJobs(3);
  ASSERT_TRUE(rec.ok());
  EXPECT_EQ(*rec, std::vector<std::string>{"a"});
  EXPECT_EQ(store_->GetJob("a")->state(), v1::JOB_STATE_QUEUED);
  EXPECT_EQ(store_->GetJob("b")->state(), v1::JOB_STATE_CANCELLED);
  auto again = store_->ClaimNextJob(4);
  ASSERT_TRUE(again.ok() && again->has_value());
  EXPECT_EQ((*again)->attempts(), 2);
}

TEST_F(SqliteJobStoreTest, FinishOnlyFromRunningAndDeleteNotWhileRunning) {
  ASSERT_TRUE(store_->CreateJob(NewJob("a"), 10).ok());
  v1::JobError none;
  EXPECT_EQ(store_->FinishJob("a", v1::JOB_STATE_SUCCEEDED, none, 1).status().code(), StatusCode::kFailedPrecondition);
  ASSERT_TRUE(store_->ClaimNextJob(1).ok());
  EXPECT_EQ(store_->DeleteJob("a").code(), StatusCode::kFailedPrecondition);
  auto done = store_->FinishJob("a", v1::JOB_STATE_SUCCEEDED, none, 7);
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->end_time_ms(), 7);
  EXPECT_EQ(done->percent(), 100);
  EXPECT_EQ(*store_->ListFinishedBefore(8), std::vector<std::string>{"a"});
  EXPECT_TRUE(store_->ListFinishedBefore(7)->empty());
  EXPECT_TRUE(store_->DeleteJob("a").ok());
  EXPECT_EQ(store_->GetJob("a").status().code(), StatusCode::kNotFound);
}

TEST_F(SqliteJobStoreTest, ListPagesThroughEveryJobOnce) {
  for (int i = 0; i < 7; ++i) ASSERT_TRUE(store_->CreateJob(NewJob("j" + std::to_string(i)), 100).ok());
  ASSERT_TRUE(store_->ClaimNextJob(1).ok());
  std::vector<std::string> seen;
  std::string token;
  do {
    auto page = store_->ListJobs(v1::JOB_STATE_UNSPECIFIED, 3, token);
    ASSERT_TRUE(page.ok());
    EXPECT_LE(page->jobs.size(), 3u);
    for (const auto& j : page->jobs) seen.push_back(j.id());
    token = page->next_page_token;
  } while (!token.empty());
  EXPECT_EQ(seen.size(), 7u);
  EXPECT_EQ(seen.front(), "j0");
  EXPECT_EQ(store_->ListJobs(v1::JOB_STATE_RUNNING, 10, "")->jobs.size(), 1u);
  EXPECT_EQ(store_->ListJobs(v1::JOB_STATE_QUEUED, 10, "")->jobs.size(), 6u);
  EXPECT_EQ(store_->ListJobs(v1::JOB_STATE_QUEUED, 10, "garbage").status().code(), StatusCode::kInvalidArgument);
}

TEST_F(SqliteJobStoreTest, UploadOffsetsAreDurable) {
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
  EXPECT_FALSE(back->complete);
  ASSERT_TRUE(store_->CompleteUpload("u-x", "abc").ok());
  EXPECT_TRUE(store_->GetUpload("u-x")->complete);
  EXPECT_EQ(store_->SetUploadCommitted("u-x", 70).code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(store_->GetUpload("nope").status().code(), StatusCode::kNotFound);
}

TEST_F(SqliteJobStoreTest, UploadsInUseByAQueuedOrRunningJobAreNotExpired) {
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
  EXPECT_EQ(store_->ListUploadsBefore(1000)->size(), 2u);
  EXPECT_FALSE(*store_->DeleteUploadIfUnused("u-used", 1000));
  EXPECT_TRUE(*store_->DeleteUploadIfUnused("u-free", 1000));
  EXPECT_FALSE(*store_->DeleteUploadIfUnused("u-young", 1000));
  // Once its job has finished, the upload may go.
  ASSERT_TRUE(store_->ClaimNextJob(1).ok());
  ASSERT_TRUE(store_->FinishJob("a", v1::JOB_STATE_SUCCEEDED, v1::JobError(), 2).ok());
  EXPECT_TRUE(*store_->DeleteUploadIfUnused("u-used", 1000));
  EXPECT_EQ(store_->GetUpload("u-used").status().code(), StatusCode::kNotFound);
}

TEST(SqliteJobStoreMigrationTest, SchemaVersion1IsUpgradedInPlace) {
  const auto path = std::filesystem::temp_directory_path() / ("symscan_v1_" + std::to_string(::getpid()) + ".db");
  std::filesystem::remove(path);
  {
    // A version-1 database as the first release wrote it: jobs without the upload_id column.
    auto s = SqliteJobStore::Open(path.string());
    ASSERT_TRUE(s.ok());
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    v1::Job j;
    j.set_id("old");
    j.set_upload_id("u-old");
    const std::string body = j.SerializeAsString();
    ASSERT_EQ(sqlite3_exec(db, "DROP TABLE jobs; CREATE TABLE jobs(seq INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT NOT NULL UNIQUE, "
                               "state INTEGER NOT NULL, priority INTEGER NOT NULL, idempotency_key TEXT UNIQUE, "
                               "end_ms INTEGER NOT NULL DEFAULT 0, body BLOB NOT NULL); PRAGMA user_version = 1;",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db, "INSERT INTO jobs(id, state, priority, body) VALUES('old', 1, 0, ?)", -1, &st, nullptr);
    sqlite3_bind_blob(st, 1, body.data(), static_cast<int>(body.size()), SQLITE_TRANSIENT);
    ASSERT_EQ(sqlite3_step(st), SQLITE_DONE);
    sqlite3_finalize(st);
    sqlite3_close(db);
  }
  auto s = SqliteJobStore::Open(path.string());
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ((*s)->GetJob("old")->upload_id(), "u-old");
  UploadRecord u;
  u.id = "u-old";
  u.file_name = "a.ply";
  ASSERT_TRUE((*s)->CreateUpload(u).ok());
  EXPECT_FALSE(*(*s)->DeleteUploadIfUnused("u-old", 1));  // its queued job still needs it
  s->reset();
  std::filesystem::remove(path);
}

TEST(SqliteJobStoreOpenTest, UnwritableLocationIsANamedError) {
  auto s = SqliteJobStore::Open("/nonexistent-dir/sub/jobs.db");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("/nonexistent-dir/sub/jobs.db"), std::string::npos);
}

}  // namespace
}  // namespace symscan::server
