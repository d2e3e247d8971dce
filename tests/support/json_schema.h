// Checks output files against their JSON Schema (docs/schema/) with Debian's
// python3-jsonschema, run as tests/support/validate_json_schema.py under /usr/bin/python3.
// Every test that writes a result.json checks it:
//   EXPECT_TRUE(testing::MatchesResultSchema(dir + "/result.json"));
#pragma once

#include <gtest/gtest.h>

#include <string>

namespace symscan::testing {

// docs/schema/result.schema.json in this source tree: the symscan.result/1 format.
std::string ResultSchemaPath();

// Success when the JSON file at `json_path` is valid under the schema at `schema_path`;
// otherwise a failure carrying the validator's messages (one line per violation, with the
// JSON pointer of the offending value).
::testing::AssertionResult MatchesSchema(const std::string& json_path, const std::string& schema_path);

// MatchesSchema(json_path, ResultSchemaPath()).
::testing::AssertionResult MatchesResultSchema(const std::string& json_path);

// docs/schema/grammar.schema.json: the symscan.grammar/1 format.
std::string GrammarSchemaPath();
::testing::AssertionResult MatchesGrammarSchema(const std::string& json_path);

}  // namespace symscan::testing
