#include "engine/io/atomic_file.h"

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "tests/support/test_files.h"

namespace symscan {
namespace {

bool Contains(const Status& s, const std::string& part) { return s.message().find(part) != std::string::npos; }

TEST(AtomicFileTest, CommitRenamesTheTemporaryFileOverThePath) {
  testing::TempDir dir;
  const std::string path = dir.File("out.txt");
  testing::WriteFile(path, "old content");
  AtomicFile f(path, "TestWriter");
  ASSERT_TRUE(f.Open().ok());
  ASSERT_TRUE(f.Write("new ").ok());
  ASSERT_TRUE(f.Write("").ok());
  ASSERT_TRUE(f.Write("content").ok());
  // Until the commit, readers see the old file; the new bytes sit in <path>.tmp.
  EXPECT_EQ(testing::ReadFile(path), "old content");
  EXPECT_TRUE(std::filesystem::exists(path + ".tmp"));
  ASSERT_TRUE(f.Commit().ok());
  EXPECT_EQ(testing::ReadFile(path), "new content");
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

TEST(AtomicFileTest, AnUncommittedFileLeavesThePathUntouched) {
  testing::TempDir dir;
  const std::string path = dir.File("out.txt");
  testing::WriteFile(path, "old content");
  {
    AtomicFile f(path, "TestWriter");
    ASSERT_TRUE(f.Open().ok());
    ASSERT_TRUE(f.Write("half a fi").ok());
  }
  EXPECT_EQ(testing::ReadFile(path), "old content");
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

TEST(AtomicFileTest, WriteAndCommitNeedAnOpenFile) {
  testing::TempDir dir;
  const std::string path = dir.File("out.txt");
  AtomicFile f(path, "TestWriter");
  const Status w = f.Write("x");
  EXPECT_EQ(w.code(), StatusCode::kFailedPrecondition);
  EXPECT_TRUE(Contains(w, "TestWriter")) << w.message();
  EXPECT_TRUE(Contains(w, path + ".tmp is not open")) << w.message();
  EXPECT_EQ(f.Commit().code(), StatusCode::kFailedPrecondition);
  ASSERT_TRUE(f.Open().ok());
  ASSERT_TRUE(f.Commit().ok());
  // The object is finished after a commit.
  EXPECT_EQ(f.Commit().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(f.Write("x").code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(testing::ReadFile(path), "");
}

TEST(AtomicFileTest, AMissingDirectoryIsReportedWithTheWriterAndPath) {
  testing::TempDir dir;
  const std::string path = dir.File("no/such/dir/out.txt");
  AtomicFile f(path, "TestWriter");
  const Status s = f.Open();
  EXPECT_EQ(s.code(), StatusCode::kInternal);
  EXPECT_TRUE(Contains(s, "TestWriter: cannot create " + path + ".tmp")) << s.message();
  const Status once = WriteFileAtomically(path, "abc", "OneShot");
  EXPECT_EQ(once.code(), StatusCode::kInternal);
  EXPECT_TRUE(Contains(once, "OneShot")) << once.message();
}

TEST(AtomicFileTest, AFailedRenameRemovesTheTemporaryFile) {
  testing::TempDir dir;
  // A non-empty directory at the path: the data is written, but the rename cannot replace it.
  const std::string path = dir.File("taken");
  std::filesystem::create_directories(path + "/inside");
  const Status s = WriteFileAtomically(path, "abc", "TestWriter");
  EXPECT_EQ(s.code(), StatusCode::kInternal);
  EXPECT_TRUE(Contains(s, "TestWriter: cannot rename " + path + ".tmp to " + path)) << s.message();
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  EXPECT_TRUE(std::filesystem::is_directory(path + "/inside"));
}

TEST(AtomicFileTest, APipeIsWrittenInPlaceAndStaysAPipe) {
  // As /dev/null or /dev/stdout given as --out: a rename would replace the node with a file.
  testing::TempDir dir;
  const std::string path = dir.File("pipe");
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] {
    std::ifstream in(path, std::ios::binary);
    got.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  });
  const Status st = WriteFileAtomically(path, "through the pipe", "TestWriter");
  reader.join();
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_EQ(got, "through the pipe");
  EXPECT_TRUE(std::filesystem::is_fifo(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

TEST(AtomicFileTest, OneShotHelpersWriteTheWholeContent) {
  testing::TempDir dir;
  std::string bytes("binary\0with\xff", 12);
  bytes += std::string(100000, 'z');
  ASSERT_TRUE(WriteFileAtomically(dir.File("a.bin"), bytes, "TestWriter").ok());
  EXPECT_EQ(testing::ReadFile(dir.File("a.bin")), bytes);
  ASSERT_TRUE(WriteTextFile(dir.File("a.json"), "{}\n").ok());
  EXPECT_EQ(testing::ReadFile(dir.File("a.json")), "{}\n");
  const Status s = WriteTextFile(dir.File("missing/a.json"), "{}");
  EXPECT_EQ(s.code(), StatusCode::kInternal);
  EXPECT_TRUE(Contains(s, "WriteTextFile: cannot create")) << s.message();
}

}  // namespace
}  // namespace symscan
