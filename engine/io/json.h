// Json: the value type of the engine's JSON output files (stats.json, bases.json,
// result.json) and their serialisation. It is nlohmann::ordered_json, so objects keep their
// insertion order and files diff cleanly. This header only forward-declares the type; a .cpp
// that builds or reads values includes <nlohmann/json.hpp>.
#pragma once

#include <string>

#include <nlohmann/json_fwd.hpp>

namespace symscan {

using Json = nlohmann::ordered_json;

// The text of `value` with a trailing newline: `indent` spaces per nesting level, or on one
// line when `indent` <= 0. Non-finite numbers are written as null (JSON has no NaN or
// infinity). Bytes in strings that are not valid UTF-8 (a Latin-1 file name) are written as
// U+FFFD, so no content makes it fail.
std::string DumpJson(const Json& value, int indent = 2);

}  // namespace symscan
