// The CLI's script contract against a real server: `submit` prints the job id alone on
// stdout, `status` prints the state first, `watch` exits 0 exactly on success, `results`
// writes the same files as a local `detect`, and failures have stable exit codes.
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "engine/io/ply_writer.h"
#include "tests/support/glyph_plate.h"
#include "tests/support/json_schema.h"
#include "tests/support/server_process.h"

namespace symscan {
namespace {
namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string out, err;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class RemoteCommandsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = testing::ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/data");
    ASSERT_NE(server_, nullptr);
    const auto plate = testing::GenerateGlyphPlate({.copies_per_type = 3, .spacing = 0.012, .seed = 3});
    scan_ = dir_.path() + "/plate.ply";
    ASSERT_TRUE(WritePly(scan_, plate.cloud).ok());
  }
  CliRun Cli(const std::string& args, const std::string& env = "") {
    const std::string out = dir_.path() + "/stdout", err = dir_.path() + "/stderr";
    const std::string cmd = env + " " + std::string(SYMSCAN_CLI_PATH) + " " + args + " >" + out + " 2>" + err;
    const int rc = std::system(cmd.c_str());
    return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, Slurp(out), Slurp(err)};
  }
  std::string Server() const { return " --server " + server_->address(); }

  testing::TempDir dir_{"cli_remote"};
  std::unique_ptr<testing::ServerProcess> server_;
  std::string scan_;
};

TEST_F(RemoteCommandsTest, SubmitWatchStatusResultsFollowTheScriptContract) {
  const CliRun submit = Cli("submit " + scan_ + " --seed 2 --quiet" + Server());
  ASSERT_EQ(submit.code, 0) << submit.err;
  EXPECT_TRUE(std::regex_match(submit.out, std::regex("j-[0-9a-f]{16}\n"))) << "stdout: '" << submit.out << "'";
  const std::string job = submit.out.substr(0, submit.out.size() - 1);
  const CliRun watch = Cli("watch " + job + Server());
  EXPECT_EQ(watch.code, 0) << watch.err;
  EXPECT_TRUE(watch.out.empty());
  const CliRun status = Cli("status " + job, "SYMSCAN_SERVER=" + server_->address());
  ASSERT_EQ(status.code, 0) << status.err;
  EXPECT_EQ(status.out.substr(0, status.out.find('\n')), "succeeded");
  const CliRun results = Cli("results " + job + " --out " + dir_.path() + "/remote" + Server());
  ASSERT_EQ(results.code, 0) << results.err;
  const CliRun local = Cli("detect " + scan_ + " --seed 2 --quiet --out " + dir_.path() + "/local");
  ASSERT_EQ(local.code, 0) << local.err;
  EXPECT_TRUE(testing::MatchesResultSchema(dir_.path() + "/local/result.json"));
  EXPECT_TRUE(testing::MatchesResultSchema(dir_.path() + "/remote/result.json"));
  for (const auto& e : fs::directory_iterator(dir_.path() + "/local")) {
    const std::string name = e.path().filename().string();
    if (name == "result.json") continue;  // timings differ (compared in service_test)
    EXPECT_TRUE(Slurp(e.path().string()) == Slurp(dir_.path() + "/remote/" + name)) << name;
  }
  const CliRun list = Cli("list --state succeeded" + Server());
  ASSERT_EQ(list.code, 0);
  EXPECT_EQ(list.out.rfind(job + "\tsucceeded\tdetect\t100%\tplate.ply\n", 0), 0u) << list.out;
  const CliRun health = Cli("health" + Server());
  EXPECT_EQ(health.code, 0);
  EXPECT_EQ(health.out, "SERVING\n");
}

TEST_F(RemoteCommandsTest, FailuresHaveStableExitCodes) {
  // A bad engine parameter is refused before the upload, naming the setting.
  const CliRun bad = Cli("submit " + scan_ + " --epsilon-res -1 --quiet" + Server());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("epsilon_res must be a positive finite length"), std::string::npos) << bad.err;
  EXPECT_TRUE(bad.out.empty());
  // A job that fails: watch exits non-zero with the job's error, status says "failed".
  std::ofstream(dir_.path() + "/empty.ply") << "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                                               "property float y\nproperty float z\nend_header\n";
  const CliRun submit = Cli("submit " + dir_.path() + "/empty.ply --quiet" + Server());
  ASSERT_EQ(submit.code, 0) << submit.err;
  const std::string job = submit.out.substr(0, submit.out.size() - 1);
  const CliRun watch = Cli("watch " + job + " --quiet" + Server());
  EXPECT_EQ(watch.code, 3) << watch.err;
  EXPECT_NE(watch.err.find("no usable points"), std::string::npos) << watch.err;
  EXPECT_EQ(Cli("status " + job + Server()).out.substr(0, 7), "failed\n");
  // Unknown job, missing file, unreachable server, usage.
  EXPECT_EQ(Cli("status j-0000000000000000" + Server()).code, 3);
  EXPECT_EQ(Cli("submit /no/such/scan.ply" + Server()).code, 3);
  server_->Kill();
  const CliRun down = Cli("health --server 127.0.0.1:1");
  EXPECT_EQ(down.code, 5) << down.err;
  EXPECT_EQ(Cli("watch").code, 2);
}

// A token sent without TLS is said so on stderr; --quiet silences it; stdout stays the result.
TEST_F(RemoteCommandsTest, ATokenWithoutTlsIsWarnedAbout) {
  const CliRun loud = Cli("list --token t" + Server());
  EXPECT_EQ(loud.code, 0) << loud.err;
  EXPECT_NE(loud.err.find("without TLS"), std::string::npos) << loud.err;
  const CliRun quiet = Cli("list --token t --quiet" + Server());
  EXPECT_EQ(quiet.code, 0) << quiet.err;
  EXPECT_EQ(quiet.err.find("without TLS"), std::string::npos) << quiet.err;
  EXPECT_EQ(quiet.out, loud.out);
}

// A pipeline that retries `submit` after its own crash gets the first job back, and the
// bytes the server already has are not sent again.
TEST_F(RemoteCommandsTest, ARetriedSubmitWithTheSameKeyReturnsTheFirstJobWithoutUploadingAgain) {
  const CliRun first = Cli("submit " + scan_ + " --seed 2 --quiet --idempotency-key nightly-7" + Server());
  ASSERT_EQ(first.code, 0) << first.err;
  const CliRun again = Cli("submit " + scan_ + " --seed 2 --quiet --idempotency-key nightly-7" + Server());
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.out, first.out);
  const std::string log = server_->Log();
  std::size_t starts = 0;
  for (std::size_t at = log.find("event=start "); at != std::string::npos; at = log.find("event=start ", at + 1)) ++starts;
  EXPECT_EQ(starts, 1u) << log;
  EXPECT_EQ(log.find("event=resume"), std::string::npos) << log;
  // Other parameters under the same key are another request: refused, naming the key.
  const CliRun clash = Cli("submit " + scan_ + " --seed 3 --quiet --idempotency-key nightly-7" + Server());
  EXPECT_NE(clash.code, 0);
  EXPECT_NE(clash.err.find("nightly-7"), std::string::npos) << clash.err;
}

}  // namespace
}  // namespace symscan
