// S3ObjectStore against a real S3-compatible server process (s3rver; tests/support/s3_server.sh,
// started by ./dev.sh test as SYMSCAN_TEST_S3). s3rver parses the requests (signed with AWS
// Signature V4 by libcurl) but does not verify their signatures: single and
// multipart puts with their sha256, reads checked against it, listing with a prefix, deletes,
// and errors that name the key and the endpoint but never the secret.
#include "server/objects/s3_object_store.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "server/uploads/sha256.h"

namespace symscan::server {
namespace {
namespace fs = std::filesystem;

bool Required() {
  const char* r = std::getenv("SYMSCAN_REQUIRE_S3");
  return r && std::string(r) == "1";
}

class S3ObjectStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* endpoint = std::getenv("SYMSCAN_TEST_S3");
    if (!endpoint || !*endpoint) {
      const std::string why = "SYMSCAN_TEST_S3 is not set (./dev.sh test starts s3rver and sets it)";
      if (Required()) FAIL() << why;
      GTEST_SKIP() << why;
    }
    static std::atomic<int> n{0};
    options_.endpoint = endpoint;
    options_.bucket = "symscan-test-" + std::to_string(::getpid()) + "-" + std::to_string(n++);
    options_.prefix = "farm/a";
    options_.access_key_id = "S3RVER";
    options_.secret_access_key = "S3RVER";
    options_.part_bytes = 5 << 20;
    auto s = S3ObjectStore::Open(options_);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    store_ = std::move(s).value();
    ASSERT_TRUE(store_->CreateBucket().ok());
    dir_ = fs::temp_directory_path() / ("symscan_s3_" + options_.bucket);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  std::string WriteRandom(const std::string& name, std::size_t bytes, unsigned seed) {
    std::string data(bytes, '\0');
    std::mt19937 rng(seed);
    for (char& c : data) c = static_cast<char>(rng());
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << data;
    return path;
  }
  static std::string Read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  S3Options options_;
  std::unique_ptr<S3ObjectStore> store_;
  fs::path dir_;
};

TEST_F(S3ObjectStoreTest, SmallAndMultipartObjectsComeBackWithTheirSha256) {
  // Empty, small, exactly one part, exactly two parts, and two parts and a bit (5 MiB parts).
  for (const auto& [name, bytes] : std::vector<std::pair<std::string, std::size_t>>{
           {"empty.ply", 0}, {"small.ply", 1234}, {"one.ply", 5 << 20}, {"two.ply", 10 << 20}, {"large.ply", 12 << 20}}) {
    const std::string path = WriteRandom(name, bytes, static_cast<unsigned>(bytes));
    const std::string sha = *Sha256File(path);
    ASSERT_TRUE(store_->PutFile("uploads/" + name, path, sha).ok()) << name;
    auto info = store_->Head("uploads/" + name);
    ASSERT_TRUE(info.ok()) << info.status().ToString();
    EXPECT_EQ(info->size, bytes);
    EXPECT_EQ(info->sha256, sha);
    const std::string back = (dir_ / ("back-" + name)).string();
    ASSERT_TRUE(store_->GetFile("uploads/" + name, back).ok());
    EXPECT_EQ(Read(back), Read(path));
    EXPECT_FALSE(fs::exists(back + ".part"));
  }
}

TEST_F(S3ObjectStoreTest, ListAndDeleteWorkOnAPrefix) {
  const std::string path = WriteRandom("f", 100, 1);
  const std::string sha = *Sha256File(path);
  for (const char* key : {"results/j-1/1/out/result.json", "results/j-1/1/stored_result.pb", "results/j-2/1/out/a.ply",
                          "uploads/u-1.ply"})
    ASSERT_TRUE(store_->PutFile(key, path, sha).ok()) << key;
  auto keys = store_->List("results/j-1/");
  ASSERT_TRUE(keys.ok()) << keys.status().ToString();
  EXPECT_EQ(*keys, (std::vector<std::string>{"results/j-1/1/out/result.json", "results/j-1/1/stored_result.pb"}));
  ASSERT_TRUE(store_->DeletePrefix("results/j-1/").ok());
  EXPECT_TRUE(store_->List("results/j-1/")->empty());
  EXPECT_EQ(store_->List("results/")->size(), 1u);
  EXPECT_EQ(store_->Head("results/j-1/1/stored_result.pb").status().code(), StatusCode::kNotFound);
  EXPECT_TRUE(store_->DeletePrefix("nothing/").ok());
}

TEST_F(S3ObjectStoreTest, AMissingObjectIsNotFoundAndATamperedOneIsDataLoss) {
  auto missing = store_->GetFile("uploads/none.ply", (dir_ / "none").string());
  EXPECT_EQ(missing.code(), StatusCode::kNotFound) << missing.ToString();
  EXPECT_NE(missing.message().find("uploads/none.ply"), std::string::npos);
  EXPECT_NE(missing.message().find("NoSuchKey"), std::string::npos) << missing.message();  // the error's XML, read back
  for (const auto& e : fs::directory_iterator(dir_)) EXPECT_EQ(e.path().filename().string().find("none"), std::string::npos);
  // An object whose recorded sha256 does not match its bytes.
  const std::string path = WriteRandom("g", 500, 2);
  ASSERT_TRUE(store_->PutFile("uploads/g.ply", path, std::string(64, 'a')).ok());
  auto bad = store_->GetFile("uploads/g.ply", (dir_ / "g-back").string());
  EXPECT_EQ(bad.code(), StatusCode::kDataLoss) << bad.ToString();
  EXPECT_FALSE(fs::exists(dir_ / "g-back"));
  // Two fetches of one key at once each get the whole object.
  const std::string big = WriteRandom("h", 3 << 20, 3);
  ASSERT_TRUE(store_->PutFile("uploads/h.ply", big, *Sha256File(big)).ok());
  Status s1, s2;
  std::thread t1([&] { s1 = store_->GetFile("uploads/h.ply", (dir_ / "h1").string()); });
  std::thread t2([&] { s2 = store_->GetFile("uploads/h.ply", (dir_ / "h1").string()); });
  t1.join();
  t2.join();
  EXPECT_TRUE(s1.ok() && s2.ok()) << s1.ToString() << " / " << s2.ToString();
  EXPECT_EQ(Read((dir_ / "h1").string()), Read(big));
}

// s3rver accepts any signature, so a wrong secret cannot be tested here.
TEST_F(S3ObjectStoreTest, AnUnreachableEndpointIsUnavailableAndNamed) {
  S3Options o = options_;
  o.endpoint = "http://127.0.0.1:1";
  o.connect_timeout_s = 2;
  auto u = S3ObjectStore::Open(o);
  ASSERT_TRUE(u.ok());
  auto r = (*u)->Head("k");
  EXPECT_EQ(r.status().code(), StatusCode::kUnavailable) << r.status().ToString();
  EXPECT_NE(r.status().message().find("127.0.0.1:1"), std::string::npos);
}

TEST(S3UrlTest, BucketAndPrefixAreParsedAndBadValuesNamed) {
  S3Options o;
  ASSERT_TRUE(ParseS3Url("s3://scans/farm/a/", o).ok());
  EXPECT_EQ(o.bucket, "scans");
  EXPECT_EQ(o.prefix, "farm/a");
  ASSERT_TRUE(ParseS3Url("s3://scans", o).ok());
  EXPECT_EQ(o.prefix, "");
  EXPECT_EQ(ParseS3Url("http://scans", o).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseS3Url("s3://", o).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseS3Url("s3://Upper_Case/x", o).code(), StatusCode::kInvalidArgument);
  S3Options none;
  none.bucket = "b";
  EXPECT_NE(none.Validate().message().find("no credentials"), std::string::npos);
}

}  // namespace
}  // namespace symscan::server
