#include "tests/support/json_schema.h"

#include <sys/wait.h>

#include <cstdio>

namespace symscan::testing {
namespace {

// One shell word, whatever `s` holds.
std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

std::string ResultSchemaPath() { return SYMSCAN_RESULT_SCHEMA; }

std::string GrammarSchemaPath() { return SYMSCAN_GRAMMAR_SCHEMA; }

::testing::AssertionResult MatchesSchema(const std::string& json_path, const std::string& schema_path) {
  // /usr/bin/python3: the interpreter that sees Debian's python3-jsonschema.
  const std::string command = "/usr/bin/python3 -B " + ShellQuote(SYMSCAN_SCHEMA_VALIDATOR) + " " + ShellQuote(schema_path) +
                              " " + ShellQuote(json_path) + " 2>&1";
  std::FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return ::testing::AssertionFailure() << "cannot run " << command;
  std::string output;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) output.append(buf, n);
  const int status = pclose(pipe);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << json_path << " does not match " << schema_path << ":\n" << output;
}

::testing::AssertionResult MatchesResultSchema(const std::string& json_path) {
  return MatchesSchema(json_path, ResultSchemaPath());
}

::testing::AssertionResult MatchesGrammarSchema(const std::string& json_path) {
  return MatchesSchema(json_path, GrammarSchemaPath());
}

}  // namespace symscan::testing
