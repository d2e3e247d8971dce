// Local (in-process) commands of the symscan CLI: `features` and `info`.
#pragma once

#include <string>
#include <vector>

namespace symscan::cli {

// Returns the process exit code (see exit_codes.h).
int RunFeaturesCommand(const std::vector<std::string>& args);
int RunDetectCommand(const std::vector<std::string>& args);
int RunInfoCommand(const std::vector<std::string>& args);
int RunRenderCommand(const std::vector<std::string>& args);

}  // namespace symscan::cli
