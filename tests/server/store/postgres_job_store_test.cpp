// What only PostgresJobStore does, on a real PostgreSQL (tests/support/test_postgres.h):
// concurrent claims from several replicas, LISTEN/NOTIFY, replicas migrating together, a
// newer schema refused, and connection errors that name the server but not the password.
#include "server/store/postgres_job_store.h"

#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

#include "server/jobs/job_events.h"
#include "tests/support/test_postgres.h"

namespace symscan::server {
namespace {

class PostgresJobStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    pg_ = testing::TestPostgres::Create(why);
    if (!pg_) {
      if (testing::PostgresRequired()) FAIL() << why;
      GTEST_SKIP() << why;
    }
  }
  std::unique_ptr<PostgresJobStore> Open(int pool = 4) {
    PostgresStoreOptions o;
    o.url = pg_->url();
    o.pool_size = pool;
    auto s = PostgresJobStore::Open(o);
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    if (!s.ok()) return nullptr;
    UploadRecord u;  // the upload NewJob's jobs read (once per database)
    u.id = "u";
    u.file_name = "scan.ply";
    (void)(*s)->CreateUpload(u);
    return std::move(s).value();
  }
  static v1::Job NewJob(const std::string& id) {
    v1::Job j;
    j.set_id(id);
    j.set_upload_id("u");
    return j;
  }
  std::unique_ptr<testing::TestPostgres> pg_;
};

TEST_F(PostgresJobStoreTest, ConcurrentClaimsFromThreeReplicasNeverShareAJob) {
  std::vector<std::unique_ptr<PostgresJobStore>> replicas;
  for (int i = 0; i < 3; ++i) replicas.push_back(Open());
  constexpr int kJobs = 150;
  for (int i = 0; i < kJobs; ++i) ASSERT_TRUE(replicas[i % 3]->CreateJob(NewJob("j" + std::to_string(i)), 1000).ok());
  std::mutex mu;
  std::map<std::string, int> claims;
  std::atomic<int> errors{0};
  std::vector<std::thread> workers;
  for (int w = 0; w < 9; ++w) {
    workers.emplace_back([&, w] {
      JobStore& store = *replicas[w % 3];
      const LeaseOptions lease{"replica-" + std::to_string(w % 3), 60000};
      for (;;) {
        auto j = store.ClaimNextJob(1000, lease);
        if (!j.ok()) {
          ++errors;
          continue;
        }
        if (!j->has_value()) return;
        {
          std::lock_guard lock(mu);
          ++claims[(*j)->id()];
        }
        if (!store.FinishJob((*j)->id(), (*j)->attempts(), v1::JOB_STATE_SUCCEEDED, v1::JobError(), 2000).ok()) ++errors;
      }
    });
  }
  for (auto& t : workers) t.join();
  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(claims.size(), static_cast<std::size_t>(kJobs));
  for (const auto& [id, n] : claims) EXPECT_EQ(n, 1) << id;
  EXPECT_EQ(*replicas[0]->CountJobs(v1::JOB_STATE_SUCCEEDED), static_cast<std::size_t>(kJobs));
  // A claim, a finish and a look-up cost a handful of statements each.
  std::uint64_t trips = 0;
  for (const auto& r : replicas) trips += r->round_trips();
  EXPECT_LT(trips, static_cast<std::uint64_t>(kJobs) * 20);
}

TEST_F(PostgresJobStoreTest, TheSameIdempotencyKeyFromTwoReplicasAtOnceIsOneJob) {
  auto a = Open(), b = Open();
  std::vector<std::thread> threads;
  std::mutex mu;
  std::vector<std::string> ids;
  for (int i = 0; i < 8; ++i) {
    threads.emplace_back([&, i] {
      v1::Job j = NewJob("k" + std::to_string(i));
      j.set_idempotency_key("same-key");
      auto r = (i % 2 ? *a : *b).CreateJob(j, 100);
      ASSERT_TRUE(r.ok()) << r.status().ToString();
      std::lock_guard lock(mu);
      ids.push_back(r->job.id());
    });
  }
  for (auto& t : threads) t.join();
  ASSERT_EQ(ids.size(), 8u);
  for (const std::string& id : ids) EXPECT_EQ(id, ids.front());
  EXPECT_EQ(*a->CountJobs(v1::JOB_STATE_QUEUED), 1u);
}

TEST_F(PostgresJobStoreTest, NotificationsReachTheOtherReplicas) {
  auto a = Open(), b = Open();
  std::mutex mu;
  std::condition_variable cv;
  int queued = 0;
  std::vector<std::string> cancels;
  b->Subscribe(StoreNotifications{[&] {
                                    std::lock_guard lock(mu);
                                    ++queued;
                                    cv.notify_all();
                                  },
                                  [&](const std::string& id) {
                                    std::lock_guard lock(mu);
                                    cancels.push_back(id);
                                    cv.notify_all();
                                  }});
  {
    // Subscribing looks once (notifications sent while not listening are lost).
    std::unique_lock lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(20), [&] { return queued >= 1; }));
    queued = 0;
  }
  ASSERT_TRUE(a->CreateJob(NewJob("n1"), 10).ok());
  {
    std::unique_lock lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(20), [&] { return queued >= 1; })) << "no NOTIFY for the new job";
  }
  auto run = a->ClaimNextJob(1, LeaseOptions{"a", 60000});
  ASSERT_TRUE(run.ok() && run->has_value());
  ASSERT_TRUE(a->CancelJob("n1", 2).ok());
  {
    std::unique_lock lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(20), [&] { return !cancels.empty(); })) << "no NOTIFY for the cancel";
    EXPECT_EQ(cancels.front(), "n1");
  }
  b->Subscribe({});  // after this returns, no callback runs
}

TEST_F(PostgresJobStoreTest, AQueuedRowThatDoesNotDecodeIsSetAsideInsteadOfBlockingTheQueue) {
  auto store = Open();
  ASSERT_TRUE(store->CreateJob(NewJob("bad"), 10).ok());
  ASSERT_TRUE(store->CreateJob(NewJob("good"), 10).ok());
  PGconn* c = PQconnectdb(pg_->url().c_str());
  ASSERT_EQ(PQstatus(c), CONNECTION_OK);
  PQclear(PQexec(c, "UPDATE symscan_jobs SET body = '\\x0102ff'::bytea WHERE id = 'bad'"));
  PQfinish(c);
  auto first = store->ClaimNextJob(1, LeaseOptions{"a", 1000});
  EXPECT_EQ(first.status().code(), StatusCode::kDataLoss) << first.status().ToString();
  auto second = store->ClaimNextJob(1, LeaseOptions{"a", 1000});
  ASSERT_TRUE(second.ok() && second->has_value()) << second.status().ToString();
  EXPECT_EQ((*second)->id(), "good");
}

TEST_F(PostgresJobStoreTest, TheClockSkewAgainstTheServerIsMeasured) {
  auto store = Open();
  auto skew = store->ClockSkewMs(0, NowMs);
  ASSERT_TRUE(skew.ok()) << skew.status().ToString();
  EXPECT_LT(std::abs(*skew), 1000);  // one host
  auto ahead = store->ClockSkewMs(0, [] { return NowMs() + 60000; });  // a clock a minute fast
  ASSERT_TRUE(ahead.ok());
  EXPECT_LT(*ahead, -59000);
}

TEST_F(PostgresJobStoreTest, ReplicasStartingTogetherMigrateOnceAndANewerSchemaIsRefused) {
  std::vector<std::thread> threads;
  std::atomic<int> ok{0};
  for (int i = 0; i < 4; ++i)
    threads.emplace_back([&] {
      PostgresStoreOptions o;
      o.url = pg_->url();
      if (PostgresJobStore::Open(o).ok()) ++ok;
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(ok.load(), 4);
  PGconn* c = PQconnectdb(pg_->url().c_str());
  ASSERT_EQ(PQstatus(c), CONNECTION_OK);
  PGresult* r = PQexec(c, "SELECT count(*) FROM symscan_schema_version");
  ASSERT_EQ(PQresultStatus(r), PGRES_TUPLES_OK);
  EXPECT_STREQ(PQgetvalue(r, 0, 0), "1");
  PQclear(r);
  PQclear(PQexec(c, "UPDATE symscan_schema_version SET version = 99"));
  PQfinish(c);
  PostgresStoreOptions o;
  o.url = pg_->url();
  auto newer = PostgresJobStore::Open(o);
  ASSERT_FALSE(newer.ok());
  EXPECT_EQ(newer.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(newer.status().message().find("schema version 99"), std::string::npos) << newer.status().message();
}

TEST(PostgresJobStoreOpenTest, AnUnreachableServerIsUnavailableAndThePasswordIsNotRepeated) {
  PostgresStoreOptions o;
  o.url = "postgresql://symscan:s3cret-pw@127.0.0.1:1/symscan";
  o.connect_timeout_s = 2;
  auto s = PostgresJobStore::Open(o);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(s.status().message().find("127.0.0.1"), std::string::npos) << s.status().message();
  EXPECT_EQ(s.status().message().find("s3cret-pw"), std::string::npos) << s.status().message();
  o.url = "mysql://x";
  EXPECT_EQ(PostgresJobStore::Open(o).status().code(), StatusCode::kInvalidArgument);
}

TEST(RedactStoreUrlTest, PasswordsAreHidden) {
  EXPECT_EQ(RedactStoreUrl("postgresql://u:pw@h:5432/db"), "postgresql://u:***@h:5432/db");
  EXPECT_EQ(RedactStoreUrl("postgresql://u@h/db"), "postgresql://u@h/db");
  EXPECT_EQ(RedactStoreUrl("postgresql://h/db?user=u&password=pw&sslmode=require"),
            "postgresql://h/db?user=u&password=***&sslmode=require");
  EXPECT_EQ(RedactStoreUrl("sqlite:/var/lib/symscan/jobs.db"), "sqlite:/var/lib/symscan/jobs.db");
  // sslpassword= is not password=; both values are hidden.
  const std::string two = RedactStoreUrl("postgresql://h/db?sslpassword=keypw&password=SECRET9");
  EXPECT_EQ(two.find("SECRET9"), std::string::npos) << two;
  EXPECT_EQ(two.find("keypw"), std::string::npos) << two;
  EXPECT_EQ(RedactStoreUrl("u:pw@host"), "(not a URL)");
  EXPECT_EQ(ScrubPassword("invalid percent-encoded token: \"50%off\"", "postgresql://u:50%off@h/db"),
            "invalid percent-encoded token: \"***\"");
}

}  // namespace
}  // namespace symscan::server
