#include "tests/architecture/dependency_rule.h"

#include <fstream>
#include <regex>
#include <string_view>

namespace symscan::architecture {
namespace {
namespace fs = std::filesystem;

struct Forbidden {
  const char* prefix;  // an included path starting with this breaks the rule...
  const char* suffix;  // ...or one ending with this (either may be empty)
  const char* rule;
};

constexpr Forbidden kEngine[] = {
    {"server/", "", "engine/ never includes server/"},
    {"client/", "", "engine/ never includes client/"},
    {"proto/", "", "engine/ never includes proto/"},
    {"symscan/v1/", "", "engine/ never includes the generated proto headers"},
    {"grpcpp/", "", "engine/ never includes gRPC"},
    {"grpc++/", "", "engine/ never includes gRPC"},
    {"grpc/", "", "engine/ never includes gRPC"},
    {"google/protobuf/", "", "engine/ never includes protobuf"},
    {"", ".pb.h", "engine/ never includes generated protobuf code"},
};

constexpr Forbidden kSdk[] = {
    {"engine/", "", "client/sdk/ never includes engine/ (it depends on proto/ only)"},
    {"server/", "", "client/sdk/ never includes server/ (it depends on proto/ only)"},
};

bool IsSource(const fs::path& p) {
  const std::string ext = p.extension().string();
  return ext == ".h" || ext == ".hpp" || ext == ".cpp" || ext == ".cc" || ext == ".inl";
}

template <std::size_t N>
void CheckFile(const fs::path& root, const fs::path& file, const Forbidden (&rules)[N], DependencyReport& report) {
  static const std::regex kInclude(R"(^\s*#\s*include\s*[<"]([^>"]+)[>"])");
  std::ifstream in(file);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::smatch m;
    if (!std::regex_search(line, m, kInclude)) continue;
    const std::string path = m[1].str();
    for (const Forbidden& f : rules) {
      const std::string_view prefix(f.prefix), suffix(f.suffix);
      if ((!prefix.empty() && path.starts_with(prefix)) || (!suffix.empty() && path.ends_with(suffix))) {
        report.violations.push_back({fs::relative(file, root).string(), number, path, f.rule});
        break;
      }
    }
  }
  ++report.files_checked;
}

template <std::size_t N>
void CheckTree(const fs::path& root, const fs::path& dir, const Forbidden (&rules)[N], DependencyReport& report) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec))
    if (e.is_regular_file() && IsSource(e.path())) CheckFile(root, e.path(), rules, report);
}

// The engine's libraries link neither gRPC nor protobuf.
void CheckEngineLinks(const fs::path& root, DependencyReport& report) {
  static const std::regex kLink(R"((gRPC::|protobuf::|grpc\+\+|libprotobuf))");
  std::ifstream in(root / "engine/CMakeLists.txt");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::smatch m;
    if (std::regex_search(line, m, kLink))
      report.violations.push_back({"engine/CMakeLists.txt", number, m[1].str(), "engine/ never links gRPC or protobuf"});
  }
}

}  // namespace

DependencyReport CheckDependencyRule(const fs::path& root) {
  DependencyReport report;
  CheckTree(root, root / "engine", kEngine, report);
  CheckTree(root, root / "client/sdk", kSdk, report);
  CheckEngineLinks(root, report);
  return report;
}

std::string Describe(const DependencyReport& report) {
  std::string out;
  for (const DependencyViolation& v : report.violations)
    out += v.file + ":" + std::to_string(v.line) + ": includes " + v.include + " (" + v.rule + ")\n";
  return out;
}

}  // namespace symscan::architecture
