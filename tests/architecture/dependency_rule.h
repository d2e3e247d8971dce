// CheckDependencyRule: the layer rule of docs/architecture.md checked over a source tree.
//   - engine/ includes nothing of server/, client/ or proto/ (nor the generated symscan/v1
//     headers), and no gRPC or protobuf header (<grpcpp/...>, <grpc/...>,
//     <google/protobuf/...>, any .pb.h); engine/CMakeLists.txt links neither library.
//   - client/sdk/ includes nothing of engine/ or server/ (the SDK depends on proto/ only).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace symscan::architecture {

struct DependencyViolation {
  std::string file;     // relative to the root, e.g. "engine/io/ply_reader.cpp"
  int line = 0;         // 1-based
  std::string include;  // what the line includes (or links), e.g. "server/jobs/ids.h"
  std::string rule;     // the rule it breaks, e.g. "engine/ never includes server/"
};

struct DependencyReport {
  std::size_t files_checked = 0;  // C++ sources and headers read
  std::vector<DependencyViolation> violations;
};

// Reads every .h/.hpp/.cpp/.cc/.inl file under root/engine and root/client/sdk (and
// root/engine/CMakeLists.txt). Missing directories are simply not checked.
DependencyReport CheckDependencyRule(const std::filesystem::path& root);

// "engine/io/a.cpp:3: includes server/x.h (engine/ never includes server/)", one per line.
std::string Describe(const DependencyReport& report);

}  // namespace symscan::architecture
