// Replays every file in tests/fuzz/corpus/* and tests/fuzz/regressions/* through the readers
// (what the fuzzers run): each must return a status or a cloud, never crash or hang.
#include <gtest/gtest.h>

#include <filesystem>

#include "engine/io/read_scan.h"
#include "tests/support/test_files.h"

namespace symscan {
namespace {

TEST(FuzzRegressionTest, CorpusFilesNeverCrash) {
  std::size_t files = 0;
  for (const char* sub : {"corpus", "regressions"}) {
    const std::filesystem::path root = std::filesystem::path(SYMSCAN_SOURCE_DIR) / "tests/fuzz" / sub;
    if (!std::filesystem::exists(root)) continue;
    for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
      if (!e.is_regular_file()) continue;
      const std::string data = testing::ReadFile(e.path().string());
      // The corpus folder names the reader (ply/, pcd/, ...); use that as the extension.
      const std::string ext = e.path().parent_path().filename().string();
      ReadOptions ro;
      ro.max_points = 10'000'000;
      auto r = ReadScanFromMemory(data, "fuzz." + ext, ro);
      if (!r.ok()) {
        EXPECT_FALSE(r.status().message().empty()) << e.path();
      }
      ++files;
    }
  }
  EXPECT_GT(files, 10u);
}

}  // namespace
}  // namespace symscan
