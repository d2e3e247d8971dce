// symscan-server: parses the configuration, starts the service, waits for SIGTERM/SIGINT,
// then shuts down gracefully (server_app.h).
#include <csignal>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "server/app/server_app.h"
#include "server/logging/log_context.h"
#include "server/logging/log_value.h"

extern char** environ;

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  for (const std::string& a : args)
    if (a == "--help" || a == "-h") {
      std::fputs(symscan::server::ServerConfigHelp().c_str(), stdout);
      return 0;
    }
  std::map<std::string, std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string kv = *e;
    if (const auto eq = kv.find('='); eq != std::string::npos) env[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  auto config = symscan::server::LoadServerConfig(args, env);
  if (!config.ok()) {
    std::fprintf(stderr, "symscan-server: %s\n", config.status().ToString().c_str());
    return 2;
  }
  spdlog::set_level(spdlog::level::from_str(config->log_level));
  symscan::server::InstallLogPattern();
  // Signals are taken synchronously by this thread; every thread started later inherits the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  auto app = symscan::server::ServerApp::Start(*config);
  if (!app.ok()) {
    spdlog::error("event=start_failed error={}", symscan::server::LogValue(app.status().ToString()));
    return app.status().code() == symscan::StatusCode::kInvalidArgument ? 2 : 1;
  }
  int sig = 0;
  sigwait(&signals, &sig);
  spdlog::info("event=signal signal={}", sig == SIGTERM ? "SIGTERM" : "SIGINT");
  (*app)->Shutdown();
  return 0;
}
