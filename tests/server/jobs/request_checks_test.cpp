#include "server/jobs/request_checks.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace symscan::server {
namespace {

TEST(RequestChecksTest, IdsAreShortTokens) {
  EXPECT_TRUE(CheckId("id", "j-0123456789abcdef").ok());
  EXPECT_TRUE(CheckId("upload_id", "u-resume_test").ok());
  for (const std::string& bad : std::vector<std::string>{"", "../x", "a/b", "j-1\n", "a b", std::string(65, 'a'), std::string("j\0", 2)}) {
    const Status s = CheckId("upload_id", bad);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_EQ(s.message().rfind("upload_id", 0), 0u) << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  }
}

TEST(RequestChecksTest, NamesAndPathsCarryNoControlCharacters) {
  EXPECT_TRUE(CheckText("server_path", "site/scan 1.ply").ok());
  EXPECT_TRUE(CheckText("file_name", "Fassade-Süd.ply").ok());
  const Status nul = CheckText("server_path", std::string("scan.ply\0\njob=j-FORGED", 22));
  EXPECT_EQ(nul.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(nul.message(), "server_path contains a control character (byte 0x00 at offset 8); names and paths may not");
  EXPECT_EQ(CheckText("file_name", "a\nb.ply").code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(CheckText("key", "k\x7f").code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(CheckText("key", "tab\there").code(), StatusCode::kInvalidArgument);
}

TEST(RequestChecksTest, OnlyExtensionsTheReadersKnow) {
  for (const std::string ok : {"a.ply", "A.PLY", "x.las", "dir/y.pcd", "z.xyz", "m.obj", "t.stl", "p.pts"})
    EXPECT_TRUE(CheckScanExtension("file_name", ok).ok()) << ok;
  for (const std::string bad : {"scan.bin", "scan", "scan.", "scan.laz", "dir.ply/scan", ".ply.gz"}) {
    const Status s = CheckScanExtension("file_name", bad);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(s.message().find(".ply .pcd .las"), std::string::npos) << s.message();
  }
}

}  // namespace
}  // namespace symscan::server
