#include "tests/support/test_postgres.h"

#include <libpq-fe.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>

namespace symscan::testing {
namespace {

bool Exec(const std::string& url, const std::string& sql, std::string& error) {
  PGconn* c = PQconnectdb(url.c_str());
  if (PQstatus(c) != CONNECTION_OK) {
    error = PQerrorMessage(c);
    PQfinish(c);
    return false;
  }
  PQsetNoticeProcessor(c, [](void*, const char*) {}, nullptr);
  PGresult* r = PQexec(c, sql.c_str());
  const bool ok = PQresultStatus(r) == PGRES_COMMAND_OK;
  if (!ok) error = PQresultErrorMessage(r);
  PQclear(r);
  PQfinish(c);
  return ok;
}

// postgresql://host:port/db?x -> postgresql://host:port/NAME?x
std::string WithDatabase(const std::string& url, const std::string& name) {
  const auto scheme = url.find("://");
  const auto slash = url.find('/', scheme == std::string::npos ? 0 : scheme + 3);
  const auto query = url.find('?');
  const std::string head = slash == std::string::npos ? url.substr(0, query) : url.substr(0, slash);
  return head + "/" + name + (query == std::string::npos ? "" : url.substr(query));
}

}  // namespace

bool PostgresRequired() {
  const char* r = std::getenv("SYMSCAN_REQUIRE_POSTGRES");
  return r && std::string(r) == "1";
}

std::unique_ptr<TestPostgres> TestPostgres::Create(std::string& why_not) {
  const char* admin = std::getenv("SYMSCAN_TEST_POSTGRES");
  if (!admin || !*admin) {
    why_not = "SYMSCAN_TEST_POSTGRES is not set (./dev.sh test starts a temporary PostgreSQL and sets it)";
    return nullptr;
  }
  static std::atomic<int> counter{0};
  std::unique_ptr<TestPostgres> db(new TestPostgres());
  db->admin_url_ = admin;
  db->name_ = "symscan_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
  std::string error;
  Exec(db->admin_url_, "DROP DATABASE IF EXISTS " + db->name_, error);
  if (!Exec(db->admin_url_, "CREATE DATABASE " + db->name_, error)) {
    why_not = "cannot create a test database on SYMSCAN_TEST_POSTGRES: " + error;
    return nullptr;
  }
  db->url_ = WithDatabase(db->admin_url_, db->name_);
  return db;
}

TestPostgres::~TestPostgres() {
  std::string error;
  Exec(admin_url_, "DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)", error);
}

}  // namespace symscan::testing
