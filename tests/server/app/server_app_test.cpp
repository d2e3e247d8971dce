// ServerApp in-process on 127.0.0.1 port 0: start-up creates the data directory and store,
// serves health, writes the port file; a bad configuration is refused before anything starts;
// Shutdown stops serving.
#include "server/app/server_app.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>

#include <grpcpp/create_channel.h>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/support/test_files.h"

namespace symscan::server {
namespace {
namespace fs = std::filesystem;

class ServerAppTest : public ::testing::Test {
 protected:
  ServerConfig Config() const {
    ServerConfig c;
    c.listen = "127.0.0.1:0";
    c.data_dir = tmp_.File("data");
    c.port_file = tmp_.File("port");
    c.workers = 0;  // queue only: nothing runs in the background
    c.grace_seconds = 1;
    return c;
  }
  // grpc.health.v1 status of `service` on `port`; UNAVAILABLE (at once) when nothing serves.
  static grpc::Status Health(int port, const std::string& service, grpc::health::v1::HealthCheckResponse& response) {
    auto stub = grpc::health::v1::Health::NewStub(
        grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    return stub->Check(&ctx, request, &response);
  }
  testing::TempDir tmp_;
};

TEST_F(ServerAppTest, StartServesHealthAndWritesThePortFile) {
  auto app = ServerApp::Start(Config());
  ASSERT_TRUE(app.ok()) << app.status().ToString();
  const int port = (*app)->port();
  ASSERT_GT(port, 0);
  EXPECT_EQ(testing::ReadFile(tmp_.File("port")), std::to_string(port) + "\n");
  EXPECT_TRUE(fs::is_regular_file(tmp_.File("data/jobs.db")));
  EXPECT_TRUE(fs::is_directory(tmp_.File("data/uploads")));
  for (const std::string service : {"", "symscan.v1.Symscan"}) {
    grpc::health::v1::HealthCheckResponse response;
    const grpc::Status s = Health(port, service, response);
    ASSERT_TRUE(s.ok()) << service << ": " << s.error_message();
    EXPECT_EQ(response.status(), grpc::health::v1::HealthCheckResponse::SERVING) << service;
  }
  (*app)->Shutdown();
  grpc::health::v1::HealthCheckResponse response;
  EXPECT_EQ(Health(port, "", response).error_code(), grpc::StatusCode::UNAVAILABLE);
  (*app)->Shutdown();  // a second call (and the destructor's) does nothing
}

// The store is the data directory's: a second start on the same directory finds it again.
TEST_F(ServerAppTest, ASecondStartReusesTheDataDirectory) {
  {
    auto first = ServerApp::Start(Config());
    ASSERT_TRUE(first.ok()) << first.status().ToString();
  }
  const auto db_size = fs::file_size(tmp_.File("data/jobs.db"));
  auto second = ServerApp::Start(Config());
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_GT((*second)->port(), 0);
  EXPECT_GE(fs::file_size(tmp_.File("data/jobs.db")), db_size);
}

TEST_F(ServerAppTest, AnInvalidConfigIsRefusedBeforeAnythingStarts) {
  ServerConfig c = Config();
  c.workers = -1;
  auto app = ServerApp::Start(c);
  EXPECT_EQ(app.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(app.status().message().find("workers"), std::string::npos) << app.status().message();
  EXPECT_FALSE(fs::exists(tmp_.File("data")));
  EXPECT_FALSE(fs::exists(tmp_.File("port")));
}

TEST_F(ServerAppTest, ADataDirThatCannotBeCreatedIsFailedPrecondition) {
  testing::WriteFile(tmp_.File("file"), "not a directory");
  ServerConfig c = Config();
  c.data_dir = tmp_.File("file/data");
  auto app = ServerApp::Start(c);
  EXPECT_EQ(app.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(app.status().message().find("data-dir"), std::string::npos) << app.status().message();
  EXPECT_FALSE(fs::exists(tmp_.File("port")));
}

}  // namespace
}  // namespace symscan::server
