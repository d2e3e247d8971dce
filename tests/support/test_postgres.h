// TestPostgres: a fresh PostgreSQL database for one test, on the server that
// SYMSCAN_TEST_POSTGRES names (a libpq URL of a role allowed to CREATE DATABASE; `./dev.sh test`
// and CI start a temporary loopback cluster and set it). The database is dropped by the
// destructor.
//
// Without SYMSCAN_TEST_POSTGRES, Create() returns null and the reason; tests then skip,
// unless SYMSCAN_REQUIRE_POSTGRES=1 (set by ./dev.sh test), which makes that a failure.
#pragma once

#include <memory>
#include <string>

namespace symscan::testing {

class TestPostgres {
 public:
  static std::unique_ptr<TestPostgres> Create(std::string& why_not);
  ~TestPostgres();
  // The new database's URL.
  const std::string& url() const { return url_; }

 private:
  std::string admin_url_, name_, url_;
};

// True when SYMSCAN_REQUIRE_POSTGRES=1.
bool PostgresRequired();

}  // namespace symscan::testing
