// ServerConfig precedence (defaults < file < environment < flags) and named errors.
#include "server/config/server_config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace symscan::server {
namespace {

TEST(ServerConfigTest, DefaultsAreValid) {
  auto c = LoadServerConfig({}, {});
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->listen, "127.0.0.1:50051");
  EXPECT_EQ(c->workers, 1);
  EXPECT_EQ(c->queue_bound, 1000u);
  EXPECT_TRUE(c->token.empty());
}

TEST(ServerConfigTest, FlagsBeatEnvironmentWhichBeatsTheFile) {
  const auto path = std::filesystem::temp_directory_path() / ("symscan_cfg_" + std::to_string(::getpid()) + ".conf");
  {
    std::ofstream f(path);
    f << "# comment\nworkers = 3\nqueue_bound = 7\ndata-dir = /from/file\nlisten = 0.0.0.0:1\n";
  }
  auto c = LoadServerConfig({"--config", path.string(), "--listen", "127.0.0.1:0"},
                            {{"SYMSCAN_QUEUE_BOUND", "9"}, {"SYMSCAN_LISTEN", "1.2.3.4:5"}});
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->workers, 3);            // file
  EXPECT_EQ(c->queue_bound, 9u);       // env over file
  EXPECT_EQ(c->data_dir, "/from/file");
  EXPECT_EQ(c->listen, "127.0.0.1:0"); // flag over env
  std::filesystem::remove(path);
}

TEST(ServerConfigTest, BadValuesAreNamed) {
  auto bad_flag = LoadServerConfig({"--workers", "many"}, {});
  ASSERT_FALSE(bad_flag.ok());
  EXPECT_NE(bad_flag.status().message().find("workers"), std::string::npos);
  auto unknown = LoadServerConfig({"--no-such-flag", "1"}, {});
  EXPECT_NE(unknown.status().message().find("--no-such-flag"), std::string::npos);
  auto env = LoadServerConfig({}, {{"SYMSCAN_RETENTION_HOURS", "-1"}});
  ASSERT_FALSE(env.ok());
  EXPECT_NE(env.status().message().find("retention-hours"), std::string::npos);
  auto missing = LoadServerConfig({"--config", "/no/such/file.conf"}, {});
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_FALSE(LoadServerConfig({"--listen"}, {}).ok());
}

TEST(ServerConfigTest, ATokenNeedsTlsOrInsecureAndTlsSettingsGoTogether) {
  auto plain = LoadServerConfig({"--token", "t"}, {});
  ASSERT_FALSE(plain.ok());
  EXPECT_NE(plain.status().message().find("--insecure"), std::string::npos) << plain.status().ToString();
  // --insecure alone means true; so does a file's "insecure = true".
  auto insecure = LoadServerConfig({"--token", "t", "--insecure", "--workers", "2"}, {});
  ASSERT_TRUE(insecure.ok()) << insecure.status().ToString();
  EXPECT_TRUE(insecure->insecure);
  EXPECT_EQ(insecure->workers, 2);
  EXPECT_TRUE(LoadServerConfig({"--token", "t", "--insecure=true"}, {}).ok());
  EXPECT_TRUE(LoadServerConfig({"--token", "t"}, {{"SYMSCAN_INSECURE", "1"}}).ok());
  EXPECT_FALSE(LoadServerConfig({"--token", "t", "--insecure", "maybe"}, {}).ok());
  EXPECT_TRUE(LoadServerConfig({"--token", "t", "--insecure", "TRUE"}, {}).ok());
  EXPECT_TRUE(LoadServerConfig({"--token", "t", "--tls-cert", "c.pem", "--tls-key", "k.pem"}, {}).ok());
  EXPECT_FALSE(LoadServerConfig({"--tls-cert", "c.pem"}, {}).ok());
  EXPECT_FALSE(LoadServerConfig({"--tls-client-ca", "ca.pem"}, {}).ok());
  EXPECT_FALSE(LoadServerConfig({"--health-listen", "nope"}, {}).ok());
  EXPECT_TRUE(LoadServerConfig({"--health-listen", "0.0.0.0:8081"}, {}).ok());
}

TEST(ServerConfigTest, StoreAndObjectStorageSettingsAreCheckedAndSecretsNotRepeated) {
  auto def = LoadServerConfig({"--data-dir", "/d"}, {});
  ASSERT_TRUE(def.ok());
  EXPECT_EQ(def->StoreUrl(), "sqlite:/d/jobs.db");
  auto pg = LoadServerConfig({}, {{"SYMSCAN_STORE", "postgresql://u:pw@db:5432/symscan"}, {"SYMSCAN_LEASE_SECONDS", "12"}});
  ASSERT_TRUE(pg.ok()) << pg.status().ToString();
  EXPECT_EQ(pg->StoreUrl(), "postgresql://u:pw@db:5432/symscan");
  EXPECT_EQ(pg->lease_seconds, 12);
  auto bad_store = LoadServerConfig({"--store", "mysql://u:hunter2@db/x"}, {});
  ASSERT_FALSE(bad_store.ok());
  EXPECT_NE(bad_store.status().message().find("store"), std::string::npos);
  EXPECT_EQ(bad_store.status().message().find("hunter2"), std::string::npos) << bad_store.status().message();
  // `--store= URL` leaves the URL as a stray argument: refused without repeating it.
  auto stray = LoadServerConfig({"--store=", "postgresql://u:hunter2@db/x"}, {});
  ASSERT_FALSE(stray.ok());
  EXPECT_EQ(stray.status().message().find("hunter2"), std::string::npos) << stray.status().message();
  EXPECT_EQ(LoadServerConfig({"--lease-seconds", "0"}, {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadServerConfig({"--store-pool", "0"}, {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadServerConfig({"--object-store", "gs://bucket"}, {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadServerConfig({"--s3-part-mib", "4"}, {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(LoadServerConfig({"--object-store", "s3://scans/farm", "--s3-part-mib", "64"}, {}).ok());
}

TEST(ServerConfigTest, HelpListsEveryOption) {
  const std::string h = ServerConfigHelp();
  for (const char* name : {"--listen", "--data-dir", "--data-root", "--queue-bound", "--max-upload-bytes", "--max-points",
                           "--retention-hours", "--token", "--tls-cert", "--tls-key", "--tls-client-ca", "--insecure",
                           "--health-listen", "--workers", "--threads-per-job", "--grace-seconds"})
    EXPECT_NE(h.find(name), std::string::npos) << name;
}

}  // namespace
}  // namespace symscan::server
