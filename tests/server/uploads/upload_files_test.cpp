// UploadFiles and UploadSession on a real SQLite job store in a temporary directory: the
// bytes on disk, the committed offset in the store, resuming, sha256 verification, and the
// refusals (bad names, size limits, wrong offsets, a second session).
#include "server/uploads/upload_files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "server/store/sqlite_job_store.h"
#include "server/uploads/sha256.h"
#include "tests/support/test_files.h"

namespace symscan::server {
namespace {
namespace fs = std::filesystem;

std::string Bytes(std::size_t n) {
  std::string s(n, '\0');
  for (std::size_t i = 0; i < n; ++i) s[i] = static_cast<char>((i * 131 + 7) % 251);
  return s;
}

class UploadFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(tmp_.path() / "uploads");
    auto store = SqliteJobStore::Open(tmp_.File("jobs.db"));
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    store_ = std::move(store).value();
    files_ = std::make_unique<UploadFiles>(tmp_.File("uploads"), *store_, /*max_size=*/1000, /*sync_bytes=*/64);
  }
  std::unique_ptr<UploadSession> Start(const std::string& id, std::uint64_t size, const std::string& name = "scan.PLY") {
    auto s = files_->Start(id, name, size, 1234);
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    return s.ok() ? std::move(s).value() : nullptr;
  }
  std::uint64_t Committed(const std::string& id) { return store_->GetUpload(id)->committed; }

  testing::TempDir tmp_;
  std::unique_ptr<SqliteJobStore> store_;
  std::unique_ptr<UploadFiles> files_;
};

TEST_F(UploadFilesTest, AWholeUploadIsVerifiedAndStored) {
  const std::string data = Bytes(300);
  auto s = Start("u-1", data.size());
  ASSERT_NE(s, nullptr);
  for (std::size_t at = 0; at < data.size(); at += 50) ASSERT_TRUE(s->Append(at, data.substr(at, 50)).ok());
  ASSERT_TRUE(s->Finish(*Sha256Hex(data)).ok());
  auto rec = store_->GetUpload("u-1");
  ASSERT_TRUE(rec.ok());
  EXPECT_TRUE(rec->complete);
  EXPECT_EQ(rec->committed, data.size());
  EXPECT_EQ(rec->sha256, *Sha256Hex(data));
  EXPECT_EQ(rec->file_name, "scan.PLY");
  EXPECT_EQ(rec->create_time_ms, 1234);
  // The data file is named by id, with the lower-cased extension that selects the reader.
  EXPECT_EQ(files_->DataPath(*rec), tmp_.File("uploads/u-1.ply"));
  EXPECT_EQ(testing::ReadFile(files_->DataPath(*rec)), data);
  s.reset();
  EXPECT_EQ(files_->Resume("u-1").status().code(), StatusCode::kFailedPrecondition);
}

TEST_F(UploadFilesTest, AnEmptyIdGetsAGeneratedOne) {
  auto s = Start("", 0);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->record().id.rfind("u-", 0), 0u);
  EXPECT_TRUE(store_->GetUpload(s->record().id).ok());
}

TEST_F(UploadFilesTest, BadIdsNamesAndSizesAreRefused) {
  for (const char* id : {"has space", "slash/", "dot.", "ünïcode"})
    EXPECT_EQ(files_->Start(id, "a.ply", 10, 0).status().code(), StatusCode::kInvalidArgument) << id;
  EXPECT_EQ(files_->Start(std::string(65, 'a'), "a.ply", 10, 0).status().code(), StatusCode::kInvalidArgument);
  for (const char* name : {"", "noext", "dir/a.ply", ".", "..", "a."})
    EXPECT_EQ(files_->Start("u-2", name, 10, 0).status().code(), StatusCode::kInvalidArgument) << name;
  EXPECT_EQ(files_->Start("u-2", "a.ply", 1001, 0).status().code(), StatusCode::kResourceExhausted);
  // Nothing was recorded by the refusals.
  EXPECT_EQ(store_->GetUpload("u-2").status().code(), StatusCode::kNotFound);
}

TEST_F(UploadFilesTest, AppendChecksOffsetAndDeclaredSize) {
  auto s = Start("u-3", 100);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->Append(5, "abc").code(), StatusCode::kFailedPrecondition);
  ASSERT_TRUE(s->Append(0, Bytes(90)).ok());
  EXPECT_EQ(s->Append(90, Bytes(11)).code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(s->written(), 90u);
  EXPECT_EQ(s->Finish(*Sha256Hex(Bytes(90))).code(), StatusCode::kFailedPrecondition);  // 10 bytes missing
}

TEST_F(UploadFilesTest, TheCommittedOffsetMovesEverySyncBytesAndAtTheEnd) {
  auto s = Start("u-4", 500);
  ASSERT_NE(s, nullptr);
  const std::string data = Bytes(500);
  ASSERT_TRUE(s->Append(0, data.substr(0, 40)).ok());
  EXPECT_EQ(Committed("u-4"), 0u);  // under sync_bytes: not yet synced
  ASSERT_TRUE(s->Append(40, data.substr(40, 40)).ok());
  EXPECT_EQ(Committed("u-4"), 80u);
  ASSERT_TRUE(s->Append(80, data.substr(80, 10)).ok());
  s.reset();  // the stream ended: what was written is synced and committed
  EXPECT_EQ(Committed("u-4"), 90u);
}

TEST_F(UploadFilesTest, ResumeDropsUnacknowledgedBytesAndContinuesTheHash) {
  const std::string data = Bytes(400);
  {
    auto s = Start("u-5", data.size());
    ASSERT_NE(s, nullptr);
    ASSERT_TRUE(s->Append(0, data.substr(0, 150)).ok());
    ASSERT_TRUE(s->Sync().ok());
  }
  // Bytes that reached the file but were never committed (a crash before the sync).
  {
    std::ofstream f(tmp_.File("uploads/u-5.ply"), std::ios::binary | std::ios::app);
    f << "garbage that must not survive";
  }
  auto r = files_->Resume("u-5");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ((*r)->written(), 150u);
  EXPECT_EQ(fs::file_size(tmp_.File("uploads/u-5.ply")), 150u);
  ASSERT_TRUE((*r)->Append(150, data.substr(150)).ok());
  ASSERT_TRUE((*r)->Finish(*Sha256Hex(data)).ok());
  EXPECT_EQ(testing::ReadFile(tmp_.File("uploads/u-5.ply")), data);
}

TEST_F(UploadFilesTest, OneSessionPerUploadAtATime) {
  auto s = Start("u-6", 10);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(files_->Resume("u-6").status().code(), StatusCode::kAborted);
  EXPECT_EQ(files_->Start("u-6", "a.ply", 10, 0).status().code(), StatusCode::kAborted);
  ASSERT_TRUE(s->Append(0, "12345").ok());
  s.reset();
  auto again = files_->Resume("u-6");
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ((*again)->written(), 5u);
  EXPECT_EQ(files_->Resume("u-missing").status().code(), StatusCode::kNotFound);
}

TEST_F(UploadFilesTest, AWrongDigestResetsTheUploadToEmpty) {
  const std::string data = Bytes(200);
  auto s = Start("u-7", data.size());
  ASSERT_NE(s, nullptr);
  ASSERT_TRUE(s->Append(0, data).ok());
  const Status bad = s->Finish(*Sha256Hex("something else"));
  EXPECT_EQ(bad.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.message().find(*Sha256Hex(data)), std::string::npos) << bad.message();
  EXPECT_EQ(s->written(), 0u);
  EXPECT_EQ(Committed("u-7"), 0u);
  EXPECT_EQ(fs::file_size(tmp_.File("uploads/u-7.ply")), 0u);
  EXPECT_FALSE(store_->GetUpload("u-7")->complete);
  // Sending the bytes again in the same session verifies against them alone.
  ASSERT_TRUE(s->Append(0, data).ok());
  ASSERT_TRUE(s->Finish(*Sha256Hex(data)).ok());
  EXPECT_TRUE(store_->GetUpload("u-7")->complete);
}

}  // namespace
}  // namespace symscan::server
