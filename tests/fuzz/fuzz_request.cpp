// libFuzzer target for the checks on what a request names: ids, names, paths, keys
// (server/jobs/request_checks.h), their escaping for the log (server/logging/log_value.h) and
// the resolution of server paths under the data root (server/jobs/server_path.h). Besides
// "no crash", it asserts what they promise: an accepted id is a short token, accepted text has
// no control character, an escaped value has none either, and a resolved path lies under the
// root.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "server/jobs/request_checks.h"
#include "server/jobs/server_path.h"
#include "server/logging/log_value.h"

namespace {

bool Control(unsigned char c) { return c < 0x20 || c == 0x7f; }

const std::string& Root() {
  static const std::string root = [] {
    char tmpl[] = "/tmp/symscan_fuzz_root_XXXXXX";
    const char* made = mkdtemp(tmpl);
    if (!made) std::abort();
    const std::string r = std::filesystem::canonical(made).string();
    std::filesystem::create_directories(r + "/site");
    std::FILE* f = std::fopen((r + "/site/scan.ply").c_str(), "w");
    if (f) std::fclose(f);
    return r;
  }();
  return root;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace symscan::server;
  const std::string s(reinterpret_cast<const char*>(data), size);
  if (CheckId("id", s).ok()) {
    if (s.empty() || s.size() > 64) std::abort();
    for (char c : s)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') std::abort();
  }
  const bool text_ok = CheckText("name", s).ok();
  bool has_control = false;
  for (char c : s) has_control = has_control || Control(static_cast<unsigned char>(c));
  if (text_ok == has_control) std::abort();
  (void)CheckScanExtension("name", s);
  const std::string logged = LogValue(s);
  for (char c : logged)
    if (Control(static_cast<unsigned char>(c))) std::abort();
  if (logged != s && (logged.size() < 2 || logged.front() != '"' || logged.back() != '"')) std::abort();
  if (text_ok && s.size() < 4096) {
    auto resolved = ResolveUnderRoot(Root(), s);
    if (resolved.ok() && resolved->rfind(Root() + "/", 0) != 0) std::abort();
  }
  return 0;
}
