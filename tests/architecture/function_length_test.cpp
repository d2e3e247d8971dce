// No function in engine/ or server/ is longer than 150 lines (docs/architecture.md, "Tests"):
// the real tree keeps the limit, the scanner finds function bodies through literals,
// comments, classes and namespaces, and the check reports a function injected into a copy.
#include "tests/architecture/function_length.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/support/test_files.h"

namespace symscan::architecture {
namespace {
namespace fs = std::filesystem;

constexpr int kLimit = 150;

// A function `name` of exactly `lines` lines (signature, lines - 2 statements, closing brace).
std::string Function(const std::string& name, int lines, const std::string& statement = "  x += 1;") {
  std::string s = "void " + name + "(int& x) {\n";
  for (int i = 0; i < lines - 2; ++i) s += statement + "\n";
  return s + "}\n";
}

std::string Spans(const std::vector<FunctionSpan>& found) {
  std::string out;
  for (const FunctionSpan& f : found)
    out += f.name + " at " + std::to_string(f.line) + ", " + std::to_string(f.length) + " lines\n";
  return out;
}

void ExpectSpan(const FunctionSpan& f, const std::string& name, int line, int length) {
  EXPECT_EQ(f.name, name);
  EXPECT_EQ(f.line, line) << name;
  EXPECT_EQ(f.length, length) << name;
}

TEST(FunctionLengthTest, TheRealTreeHasNoFunctionOverTheLimit) {
  const FunctionLengthReport report = CheckFunctionLength(SYMSCAN_SOURCE_DIR, {.max_lines = kLimit});
  EXPECT_TRUE(report.violations.empty()) << Describe(report);
  EXPECT_GT(report.files_checked, 100u);  // the walk really read engine/ and server/
  EXPECT_GT(report.functions_checked, 500u);
}

TEST(FindFunctionsTest, AFunctionSpansFromItsSignatureToItsClosingBrace) {
  const auto found = FindFunctions("// a comment\n\nint F(int a,\n      int b) {\n  return a + b;\n}\n");
  ASSERT_EQ(found.size(), 1u) << Spans(found);
  ExpectSpan(found[0], "F", 3, 4);
}

// Braces inside literals and comments open nothing: a miscount would end the first function
// early or run it into the second.
TEST(FindFunctionsTest, BracesInLiteralsAndCommentsAreNotCounted) {
  const std::string source =
      "const char* A(int n) {\n"                          // 1
      "  const char* s = \"}\\\"}\";  // } { in a comment\n"  // 2: an escaped quote inside
      "  char c = '}', d = '\\'', e = '{';\n"            // 3: character literals
      "  /* a block comment { over\n"                     // 4
      "     two lines } } */\n"                           // 5
      "  const char* r = R\"x(raw } \" ) } )x\";\n"      // 6: a raw string with a quote and `)`
      "  const char* u = u8\"{\" L\"}\";\n"               // 7: encoding prefixes
      "  int big = 1'000'000 + 0x1p-3 + '}';\n"           // 8: digit separators are no char literal
      "  return n > big ? s : r;\n"                       // 9
      "}\n"                                               // 10
      "#define OPEN {\n"                                  // 11: preprocessor lines are skipped
      "#define CLOSE(x) \\\n"                             // 12
      "  }\n"                                             // 13
      "int B() { return 2; }\n";                          // 14
  const auto found = FindFunctions(source);
  ASSERT_EQ(found.size(), 2u) << Spans(found);
  ExpectSpan(found[0], "A", 1, 10);
  ExpectSpan(found[1], "B", 14, 1);
}

TEST(FindFunctionsTest, MemberFunctionsInClassesAndNamespaces) {
  const std::string source =
      "namespace outer {\n"                                 // 1
      "namespace {\n"                                       // 2
      "struct Shape final : public Base {\n"                // 3
      " public:\n"                                          // 4
      "  Shape() : size_{1}, name_(\"{\") {\n"             // 5: an initializer list with braces
      "    ++size_;\n"                                      // 6
      "  }\n"                                               // 7
      "  ~Shape() override {}\n"                            // 8
      "  int Size() const noexcept { return size_; }\n"     // 9
      "  auto Twice() const -> int {\n"                     // 10: a trailing return type
      "    return 2 * size_;\n"                             // 11
      "  }\n"                                               // 12
      "  bool operator()(int a) const { return a > 0; }\n"  // 13
      "  int Declared(int a = {}) const;\n"                 // 14: a declaration, a braced default
      " private:\n"                                         // 15
      "  struct Inner {\n"                                  // 16
      "    void Touch() & {}\n"                             // 17
      "  };\n"                                              // 18
      "  enum class Kind : int { kA, kB };\n"               // 19
      "  int size_ = 0;\n"                                  // 20
      "  int table_[2] = {0, 1};\n"                         // 21
      "  std::vector<int> items_{1, 2};\n"                  // 22
      "};\n"                                                // 23
      "}  // namespace\n"                                   // 24
      "int Shape::Declared(int a) const {\n"                // 25
      "  return a;\n"                                       // 26
      "}\n"                                                 // 27
      "}  // namespace outer\n";                            // 28
  const auto found = FindFunctions(source);
  ASSERT_EQ(found.size(), 7u) << Spans(found);
  ExpectSpan(found[0], "Shape", 5, 3);
  ExpectSpan(found[1], "~Shape", 8, 1);
  ExpectSpan(found[2], "Size", 9, 1);
  ExpectSpan(found[3], "Twice", 10, 3);
  ExpectSpan(found[4], "operator()", 13, 1);
  ExpectSpan(found[5], "Touch", 17, 1);
  ExpectSpan(found[6], "Shape::Declared", 25, 3);
}

// Lambdas and local classes are part of the function they are written in.
TEST(FindFunctionsTest, LambdasAndLocalClassesCountAsTheirFunction) {
  const std::string source =
      "template <typename T>\n"                   // 1
      "T Outer(T x) {\n"                          // 2
      "  auto add = [&](int y) -> T {\n"          // 3
      "    return x + y;\n"                       // 4
      "  };\n"                                    // 5
      "  struct Local {\n"                        // 6
      "    int Get() const { return 1; }\n"       // 7
      "  };\n"                                    // 8
      "  return add(Local{}.Get());\n"            // 9
      "}\n"                                       // 10
      "const auto kSquare = [](int v) {\n"        // 11: a lambda at namespace scope is a function
      "  return v * v;\n"                         // 12
      "};\n";                                     // 13
  const auto found = FindFunctions(source);
  ASSERT_EQ(found.size(), 2u) << Spans(found);
  ExpectSpan(found[0], "Outer", 1, 10);
  ExpectSpan(found[1], "<lambda>", 11, 3);
}

TEST(FindFunctionsTest, InitializersExternBlocksAndConceptsAreNoFunctions) {
  const std::string source =
      "constexpr int kTable[] = {1, 2, 3};\n"                        // 1
      "std::vector<std::function<void()>> handlers{};\n"             // 2
      "void Take(Options o = {}, std::function<void()> f = [] {});\n" // 3
      "template <typename T>\n"                                      // 4
      "concept Sized = requires(T t) { t.size(); };\n"               // 5
      "extern \"C\" {\n"                                             // 6
      "int CEntry(void) { return 0; }\n"                             // 7
      "}\n";                                                         // 8
  const auto found = FindFunctions(source);
  ASSERT_EQ(found.size(), 1u) << Spans(found);
  ExpectSpan(found[0], "CEntry", 7, 1);
}

// A copy of the tree's shape with one long function at a time.
class InjectedFunctionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* dir : {"engine/core", "server/jobs", "client/cli", "tests/engine"}) fs::create_directories(tmp_.path() / dir);
    testing::WriteFile(tmp_.File("engine/core/small.cpp"), "namespace symscan {\n" + Function("Small", 20) + "}\n");
    testing::WriteFile(tmp_.File("server/jobs/small.h"), "#pragma once\ninline int Tiny() { return 1; }\n");
  }
  FunctionLengthReport Check() const { return CheckFunctionLength(tmp_.path(), {.max_lines = kLimit}); }
  testing::TempDir tmp_;
};

TEST_F(InjectedFunctionTest, A151LineFunctionFails) {
  testing::WriteFile(tmp_.File("engine/core/long.cpp"),
                     "#include \"engine/core/long.h\"\n\nnamespace symscan {\n\n" + Function("TooLong", 151) + "\n}\n");
  const FunctionLengthReport r = Check();
  ASSERT_EQ(r.violations.size(), 1u) << Describe(r);
  EXPECT_EQ(r.violations[0].file, "engine/core/long.cpp");
  ExpectSpan(r.violations[0].function, "TooLong", 5, 151);
  EXPECT_NE(Describe(r).find("engine/core/long.cpp:5: TooLong is 151 lines (limit 150)"), std::string::npos) << Describe(r);
  EXPECT_EQ(r.files_checked, 3u);
  EXPECT_EQ(r.functions_checked, 3u);
}

TEST_F(InjectedFunctionTest, A150LineFunctionPasses) {
  testing::WriteFile(tmp_.File("engine/core/long.cpp"), Function("JustRight", 150));
  const FunctionLengthReport r = Check();
  EXPECT_TRUE(r.violations.empty()) << Describe(r);
  EXPECT_EQ(r.functions_checked, 3u);
}

TEST_F(InjectedFunctionTest, ALongMemberFunctionInAServerHeaderFails) {
  std::string member = "  " + Function("Run", 160);
  testing::WriteFile(tmp_.File("server/jobs/worker.h"),
                     "#pragma once\nnamespace symscan::server {\nclass Worker {\n public:\n" + member +
                         " private:\n  int x_ = 0;\n};\n}  // namespace symscan::server\n");
  const FunctionLengthReport r = Check();
  ASSERT_EQ(r.violations.size(), 1u) << Describe(r);
  EXPECT_EQ(r.violations[0].file, "server/jobs/worker.h");
  ExpectSpan(r.violations[0].function, "Run", 5, 160);
}

// Braces in literals and comments inside a long function neither end it early nor hide it, and
// two functions of 100 lines are not read as one of 200.
TEST_F(InjectedFunctionTest, BracesInLiteralsDoNotChangeWhatIsReported) {
  testing::WriteFile(tmp_.File("engine/core/literals.cpp"),
                     Function("Closes", 151, "  s += \"}\"; c = '}'; // }") + Function("Opens", 100, "  s += \"{\"; /* { */") +
                         Function("Raw", 100, "  s += R\"({{)\";"));
  const FunctionLengthReport r = Check();
  ASSERT_EQ(r.violations.size(), 1u) << Describe(r);
  EXPECT_EQ(r.violations[0].file, "engine/core/literals.cpp");
  ExpectSpan(r.violations[0].function, "Closes", 1, 151);
  EXPECT_EQ(r.functions_checked, 5u);
}

TEST_F(InjectedFunctionTest, OnlyEngineAndServerAreChecked) {
  testing::WriteFile(tmp_.File("client/cli/long.cpp"), Function("ClientLong", 300));
  testing::WriteFile(tmp_.File("tests/engine/long_test.cpp"), Function("TestLong", 300));
  testing::WriteFile(tmp_.File("engine/core/notes.txt"), Function("NotSource", 300));
  const FunctionLengthReport r = Check();
  EXPECT_TRUE(r.violations.empty()) << Describe(r);
  EXPECT_EQ(r.files_checked, 2u);
}

}  // namespace
}  // namespace symscan::architecture
