// What only SqliteJobStore does: in-place schema migration, one process per file, named
// errors for an unusable path. The JobStore contract itself is tests/server/store/job_store_test.cpp.
#include "server/store/sqlite_job_store.h"

#include <gtest/gtest.h>

#include <sqlite3.h>

#include <filesystem>

namespace symscan::server {
namespace {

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
  // Version 3's leases: the old queued job is claimable and leased.
  auto claimed = (*s)->ClaimNextJob(10, LeaseOptions{"r", 100});
  ASSERT_TRUE(claimed.ok() && claimed->has_value()) << claimed.status().ToString();
  EXPECT_EQ((*s)->RequeueExpiredLeases(200)->requeued, std::vector<std::string>{"old"});
  UploadRecord u;
  u.id = "u-old";
  u.file_name = "a.ply";
  ASSERT_TRUE((*s)->CreateUpload(u).ok());
  EXPECT_FALSE(*(*s)->DeleteUploadIfUnused("u-old", 1));  // its queued job still needs it
  s->reset();
  std::filesystem::remove(path);
  std::filesystem::remove(path.string() + ".lock");
}

TEST(SqliteJobStoreOpenTest, ASecondProcessOnTheSameFileIsRefused) {
  const auto path = std::filesystem::temp_directory_path() / ("symscan_lock_" + std::to_string(::getpid()) + ".db");
  auto first = SqliteJobStore::Open(path.string());
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  auto second = SqliteJobStore::Open(path.string());
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(second.status().message().find("in use by another symscan-server"), std::string::npos) << second.status().message();
  first->reset();
  auto again = SqliteJobStore::Open(path.string());  // released with the first
  EXPECT_TRUE(again.ok()) << again.status().ToString();
  again->reset();
  std::filesystem::remove(path);
  std::filesystem::remove(path.string() + ".lock");
}

TEST(SqliteJobStoreOpenTest, UnwritableLocationIsANamedError) {
  auto s = SqliteJobStore::Open("/nonexistent-dir/sub/jobs.db");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("/nonexistent-dir/sub/jobs.db"), std::string::npos);
}

}  // namespace
}  // namespace symscan::server
