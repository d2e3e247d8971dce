// The dependency rule (docs/architecture.md, "Layers") holds on the real tree, and the check
// catches each kind of violation when one is injected into a copy.
#include "tests/architecture/dependency_rule.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "tests/support/test_files.h"

namespace symscan::architecture {
namespace {
namespace fs = std::filesystem;

TEST(DependencyRuleTest, TheRealTreeKeepsTheRule) {
  const DependencyReport report = CheckDependencyRule(SYMSCAN_SOURCE_DIR);
  EXPECT_TRUE(report.violations.empty()) << Describe(report);
  EXPECT_GT(report.files_checked, 50u);  // the walk really read the tree
}

// A small tree shaped like ours: clean engine and SDK files, then one injection at a time.
class InjectedTreeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(tmp_.path() / "engine/io");
    fs::create_directories(tmp_.path() / "client/sdk");
    testing::WriteFile(tmp_.File("engine/io/reader.cpp"),
                       "#include \"engine/io/reader.h\"\n\n#include <vector>\n#include \"engine/core/status.h\"\n");
    testing::WriteFile(tmp_.File("engine/io/reader.h"), "#pragma once\n#include <Eigen/Core>\n");
    testing::WriteFile(tmp_.File("engine/CMakeLists.txt"),
                       "# Never links gRPC:: or protobuf::\nadd_library(symscan_io STATIC io/reader.cpp)\n");
    testing::WriteFile(tmp_.File("client/sdk/client.cpp"),
                       "#include <grpcpp/grpcpp.h>\n#include \"symscan/v1/symscan.grpc.pb.h\"\n");
  }
  DependencyReport Check() const { return CheckDependencyRule(tmp_.path()); }
  void Append(const std::string& file, const std::string& text) {
    testing::WriteFile(tmp_.File(file), testing::ReadFile(tmp_.File(file)) + text);
  }
  // Appends `text` to `file` and returns the one violation the check must then report.
  DependencyViolation InjectOne(const std::string& file, const std::string& text) {
    Append(file, text);
    const DependencyReport r = Check();
    EXPECT_EQ(r.violations.size(), 1u) << text << Describe(r);
    return r.violations.empty() ? DependencyViolation{} : r.violations[0];
  }
  testing::TempDir tmp_;
};

TEST_F(InjectedTreeTest, ACleanTreePasses) {
  const DependencyReport r = Check();
  EXPECT_TRUE(r.violations.empty()) << Describe(r);
  EXPECT_EQ(r.files_checked, 3u);
}

TEST_F(InjectedTreeTest, AnEngineFileIncludingServerFails) {
  const DependencyViolation v = InjectOne("engine/io/reader.cpp", "#include \"server/jobs/ids.h\"\n");
  EXPECT_EQ(v.file, "engine/io/reader.cpp");
  EXPECT_EQ(v.line, 5);
  EXPECT_EQ(v.include, "server/jobs/ids.h");
}

TEST_F(InjectedTreeTest, AnEngineFileIncludingGrpcFails) {
  const DependencyViolation v = InjectOne("engine/io/reader.h", "#include <grpcpp/grpcpp.h>\n");
  EXPECT_EQ(v.file, "engine/io/reader.h");
  EXPECT_EQ(v.include, "grpcpp/grpcpp.h");
}

TEST_F(InjectedTreeTest, EveryForbiddenIncludeOfTheEngineFails) {
  const char* forbidden[] = {"#include \"client/sdk/symscan_client.h\"", "#  include \"proto/x.h\"",
                             "#include \"symscan/v1/symscan.pb.h\"",      "#include <google/protobuf/message.h>",
                             "#include <grpc/grpc.h>",                    "#include \"stored_result.pb.h\""};
  for (const char* inc : forbidden) {
    SetUp();
    EXPECT_EQ(InjectOne("engine/io/reader.cpp", std::string(inc) + "\n").file, "engine/io/reader.cpp");
  }
}

TEST_F(InjectedTreeTest, AnEngineLibraryLinkingProtobufFails) {
  const DependencyViolation v =
      InjectOne("engine/CMakeLists.txt", "target_link_libraries(symscan_io PUBLIC protobuf::libprotobuf)\n");
  EXPECT_EQ(v.file, "engine/CMakeLists.txt");
  EXPECT_EQ(v.line, 3);
}

TEST_F(InjectedTreeTest, TheSdkIncludingTheEngineOrTheServerFails) {
  Append("client/sdk/client.cpp", "#include \"engine/core/status.h\"\n#include \"server/jobs/ids.h\"\n");
  const DependencyReport r = Check();
  ASSERT_EQ(r.violations.size(), 2u) << Describe(r);
  EXPECT_EQ(r.violations[0].file, "client/sdk/client.cpp");
}

}  // namespace
}  // namespace symscan::architecture
