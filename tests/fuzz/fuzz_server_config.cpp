// libFuzzer target for symscan-server's configuration parsers: the input is used both as a
// config file and, split at newlines, as command-line arguments.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "server/config/server_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  symscan::server::ServerConfig c;
  (void)symscan::server::ApplyServerConfigText(text, "fuzz.conf", c);
  (void)c.Validate();
  std::vector<std::string> args;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= text.size(); ++i)
    if (i == text.size() || text[i] == '\n') {
      args.push_back(text.substr(start, i - start));
      start = i + 1;
    }
  for (const auto& a : args)
    if (a.rfind("--config", 0) == 0) return 0;  // would read files named by the input
  (void)symscan::server::LoadServerConfig(args, {{"SYMSCAN_WORKERS", "2"}});
  return 0;
}
