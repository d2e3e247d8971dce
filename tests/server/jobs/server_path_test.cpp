// ResolveUnderRoot on a real directory tree: files inside the root resolve; absolute paths,
// "..", symlinks that leave the root, directories and missing files are refused by code.
#include "server/jobs/server_path.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "tests/support/test_files.h"

namespace symscan::server {
namespace {
namespace fs = std::filesystem;

class ServerPathTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(tmp_.path() / "root/scans");
    fs::create_directories(tmp_.path() / "outside");
    testing::WriteFile(tmp_.File("root/scans/a.ply"), "ply\n");
    testing::WriteFile(tmp_.File("outside/secret.ply"), "ply\n");
    fs::create_symlink(tmp_.path() / "outside/secret.ply", tmp_.path() / "root/scans/link_out.ply");
    fs::create_symlink(tmp_.path() / "root/scans/a.ply", tmp_.path() / "root/link_in.ply");
  }
  std::string root() const { return tmp_.File("root"); }
  testing::TempDir tmp_;
};

TEST_F(ServerPathTest, FilesUnderTheRootResolveToTheirCanonicalPath) {
  const std::string expected = fs::canonical(tmp_.path() / "root/scans/a.ply").string();
  for (const char* rel : {"scans/a.ply", "./scans/a.ply", "scans/../scans/a.ply", "link_in.ply"}) {
    auto r = ResolveUnderRoot(root(), rel);
    ASSERT_TRUE(r.ok()) << rel << ": " << r.status().ToString();
    EXPECT_EQ(*r, expected) << rel;
  }
}

TEST_F(ServerPathTest, PathsThatLeaveTheRootAreInvalid) {
  for (const std::string& rel : {tmp_.File("root/scans/a.ply"), std::string("../outside/secret.ply"),
                                std::string("scans/../../outside/secret.ply"), std::string("scans/link_out.ply"), std::string("")}) {
    auto r = ResolveUnderRoot(root(), rel);
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << rel << ": " << r.status().ToString();
  }
}

TEST_F(ServerPathTest, MissingFilesAndDirectoriesAreNotFound) {
  EXPECT_EQ(ResolveUnderRoot(root(), "scans/b.ply").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(ResolveUnderRoot(root(), "scans").status().code(), StatusCode::kNotFound);
}

TEST_F(ServerPathTest, NoRootIsAFailedPrecondition) {
  EXPECT_EQ(ResolveUnderRoot("", "scans/a.ply").status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(ResolveUnderRoot(tmp_.File("no_such_root"), "scans/a.ply").status().code(), StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace symscan::server
