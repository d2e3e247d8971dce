// CheckFunctionLength: no function in engine/ or server/ is longer than a limit (150 lines),
// checked over a source tree.
//
// FindFunctions scans one C++ source for function definitions with a brace-matching scanner
// that skips comments, preprocessor lines, string and character literals (with escapes and
// prefixes), raw strings and digit separators. At namespace or class scope a `{` that follows
// a `)` -- optionally followed by const, volatile, noexcept, override, final, &, &&, mutable,
// a `-> type` return type, or a constructor's initializer list -- opens a function body; the
// body runs to its matching `}`, so lambdas and local classes count as part of the function
// around them. A `{` after `namespace`, `extern "C"` or a class key opens a scope that is
// scanned for functions in turn; any other brace (an initializer, a default argument's `{}`)
// is skipped. Not a C++ parser: macros are not expanded, and code under `#if 0` is read.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace symscan::architecture {

struct FunctionSpan {
  std::string name;  // the (qualified) name before its parameter list, e.g. "SymmetryGrower::Grow"
  int line = 0;      // 1-based line where the definition starts (its template header or return type)
  int length = 0;    // lines from `line` to the line of the closing brace, both included
};

// Every function definition in `source` (the text of one .h or .cpp file), in order.
std::vector<FunctionSpan> FindFunctions(std::string_view source);

struct FunctionLengthOptions {
  int max_lines = 150;                                        // a longer function is a violation; >= 1
  std::vector<std::string> directories = {"engine", "server"};  // relative to the root
};

struct LongFunction {
  std::string file;  // relative to the root, e.g. "engine/symmetry/symmetry_grower.cpp"
  FunctionSpan function;
};

struct FunctionLengthReport {
  int max_lines = 0;                  // the limit checked
  std::size_t files_checked = 0;      // .h and .cpp files read
  std::size_t functions_checked = 0;  // function definitions found in them
  std::vector<LongFunction> violations;  // longer than max_lines, by file then line
};

// Reads every .h and .cpp file under root/<directory> for each of options.directories.
// Missing directories are simply not checked.
FunctionLengthReport CheckFunctionLength(const std::filesystem::path& root, const FunctionLengthOptions& options = {});

// "engine/a.cpp:12: Grow is 151 lines (limit 150)", one per line.
std::string Describe(const FunctionLengthReport& report);

}  // namespace symscan::architecture
