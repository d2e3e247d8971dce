// The CLI's engine options against the service's Parameters: `symscan detect` (local),
// `symscan submit` (checked before any upload) and the server's ToJobSpec refuse the same
// out-of-range value with the same message, the engine's, because all three call
// JobSpec::Validate(); old flag names still work as aliases; --help lists every option with
// its default.
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "server/convert/parameters.h"
#include "tests/support/test_files.h"

namespace symscan {
namespace {

struct CliRun {
  int code = -1;
  std::string err, out;
};

class EngineOptionsTest : public ::testing::Test {
 protected:
  CliRun Cli(const std::string& args) {
    const std::string cmd = std::string(SYMSCAN_CLI_PATH) + " " + args + " >" + dir_.File("stdout") + " 2>" + dir_.File("stderr");
    const int rc = std::system(cmd.c_str());
    return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, testing::ReadFile(dir_.File("stderr")), testing::ReadFile(dir_.File("stdout"))};
  }
  // The input is never read: parameters are refused before any work.
  std::string Input() const { return dir_.File("never-read.ply"); }
  testing::TempDir dir_;
};

struct Case {
  std::string flags;                           // as a user types them
  std::function<void(v1::Parameters&)> set;    // the same value as the API takes it
  std::string message;                         // the engine's refusal
};

const std::vector<Case>& Cases() {
  static const std::vector<Case> cases = {
      {"--max-outer 0", [](v1::Parameters& p) { p.set_max_outer(0); }, "max_outer must be in [1, 100000], got 0"},
      {"--max-outer=100001", [](v1::Parameters& p) { p.set_max_outer(100001); }, "max_outer must be in [1, 100000], got 100001"},
      {"--min-points 0", [](v1::Parameters& p) { p.set_min_points(0); }, "min_points must be >= 1, got 0"},
      {"--inner-trials 0", [](v1::Parameters& p) { p.set_inner_trials(0); }, "inner_trials must be in [1, 100000], got 0"},
      {"--trials 100001", [](v1::Parameters& p) { p.set_inner_trials(100001); }, "inner_trials must be in [1, 100000], got 100001"},
      {"--candidates 5000", [](v1::Parameters& p) { p.set_candidates(5000); }, "candidates must be in [1, 1000], got 5000"},
      {"--max-failed-rounds 0", [](v1::Parameters& p) { p.set_max_failed_rounds(0); },
       "max_failed_rounds must be in [1, 1000], got 0"},
      {"--lattice-rounds -1", [](v1::Parameters& p) { p.set_lattice_rounds(-1); }, "lattice_rounds must be in [0, 1000], got -1"},
      {"--min-match-score -3", [](v1::Parameters& p) { p.set_min_match_score(-3); }, "min_match_score must be a finite value >= 0, got -3"},
      {"--epsilon-res -1", [](v1::Parameters& p) { p.set_epsilon_res(-1); }, "epsilon_res must be a positive finite length"},
      {"--threads -2", [](v1::Parameters& p) { p.set_threads(-2); }, "threads must be in [0, 1024]"},
      {"--max-points 0", [](v1::Parameters& p) { p.set_max_points(0); }, "max_points must be >= 1, got 0"},
  };
  return cases;
}

TEST_F(EngineOptionsTest, CliAndServerRefuseAnOutOfRangeValueWithTheSameMessage) {
  for (const Case& c : Cases()) {
    v1::Parameters p;
    c.set(p);
    auto server = server::ToJobSpec(v1::JOB_KIND_DETECT, p, 4, 1'000'000'000);
    ASSERT_FALSE(server.ok()) << c.flags;
    EXPECT_EQ(server.status().code(), StatusCode::kInvalidArgument) << c.flags;
    EXPECT_EQ(server.status().message(), "parameters." + c.message);

    const CliRun local = Cli("detect " + Input() + " --out " + dir_.File("out") + " " + c.flags);
    EXPECT_EQ(local.code, 2) << c.flags << ": " << local.err;
    EXPECT_EQ(local.err, "symscan: INVALID_ARGUMENT: " + c.message + "\n") << c.flags;

    // No server listens on port 1: the refusal comes before connecting or uploading.
    const CliRun remote = Cli("submit " + Input() + " --server 127.0.0.1:1 --quiet " + c.flags);
    EXPECT_EQ(remote.code, 2) << c.flags << ": " << remote.err;
    EXPECT_EQ(remote.err, "symscan: INVALID_ARGUMENT: " + c.message + "\n") << c.flags;
    EXPECT_TRUE(remote.out.empty());
  }
}

TEST_F(EngineOptionsTest, BadChoicesReadAsTheServersDo) {
  v1::Parameters p;
  p.set_normals("guess");
  auto server = server::ToJobSpec(v1::JOB_KIND_DETECT, p, 4, 1000);
  ASSERT_FALSE(server.ok());
  EXPECT_EQ(server.status().message(), "parameters.normals must be 'auto' or 'estimate', got 'guess'");
  const CliRun local = Cli("detect " + Input() + " --out " + dir_.File("out") + " --normals guess");
  EXPECT_EQ(local.code, 2);
  EXPECT_NE(local.err.find("--normals: must be 'auto' or 'estimate', got 'guess'"), std::string::npos) << local.err;
}

TEST_F(EngineOptionsTest, UnknownFlagsAndBadTypesAreUsageErrors) {
  const std::string detect = "detect " + Input() + " --out " + dir_.File("out");
  const CliRun unknown = Cli(detect + " --max-outr 3");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.err.find("--max-outr"), std::string::npos) << unknown.err;
  const CliRun not_int = Cli(detect + " --inner-trials nope");
  EXPECT_EQ(not_int.code, 2);
  EXPECT_NE(not_int.err.find("--inner-trials"), std::string::npos) << not_int.err;
  EXPECT_EQ(Cli(detect + " --min-points -1").code, 2);  // not wrapped around to 2^64 - 1
  EXPECT_EQ(Cli(detect + " --reconstruct=maybe").code, 2);
  EXPECT_EQ(Cli("detect --out " + dir_.File("out")).code, 2);  // INPUT is required
  EXPECT_EQ(Cli("watch").code, 2);                              // JOB is required
  EXPECT_EQ(Cli("bogus").code, 2);
}

TEST_F(EngineOptionsTest, HelpListsEveryOptionWithItsDefault) {
  const CliRun help = Cli("detect --help");
  ASSERT_EQ(help.code, 0) << help.err;
  for (const char* line : {"--max-outer INT=200", "--min-points UINT:NONNEGATIVE=1000", "--inner-trials,--trials INT=100",
                           "--candidates INT=5", "--min-match-score FLOAT=10", "--max-failed-rounds INT=8",
                           "--lattice-rounds INT=24", "--mls-projection,--mls", "--spacing-statistic,--spacing TEXT=auto",
                           "--normals TEXT=auto", "--mesh-lines TEXT=exact", "--threads INT=0", "--seed UINT:NONNEGATIVE=1",
                           "--non-finite drop|reject=drop", "--max-points UINT:NONNEGATIVE=1000000000",
                           "--output-frame input|local=input", "--reconstruct", "--no-global-reflections", "--no-reflection-snap", "--no-concave-split", "--labels-las"})
    EXPECT_NE(help.out.find(line), std::string::npos) << line << "\n" << help.out;
  const CliRun submit = Cli("submit --help");
  ASSERT_EQ(submit.code, 0);
  for (const char* line : {"--server TEXT=127.0.0.1:50051", "--kind detect|features=detect", "--inner-trials,--trials INT=100"})
    EXPECT_NE(submit.out.find(line), std::string::npos) << line << "\n" << submit.out;
  for (const char* command : {"features", "info", "render", "watch", "results", "status", "list", "cancel", "delete", "health"})
    EXPECT_EQ(Cli(std::string(command) + " --help").code, 0) << command;
  EXPECT_EQ(Cli("help").code, 0);
}

}  // namespace
}  // namespace symscan
