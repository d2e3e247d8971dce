// ServerProcess: a real symscan-server child process for integration tests, bound to
// 127.0.0.1 port 0 (the port is read back from --port-file), logging to DATA/../server.log.
#pragma once

#include <sys/types.h>

#include <memory>
#include <string>
#include <vector>

namespace symscan::testing {

class ServerProcess {
 public:
  // Starts `binary` with --listen 127.0.0.1:0 --data-dir `data_dir` plus `args`, and waits
  // (up to 60 s) until it serves. Returns null (with the log on stderr) if it did not start.
  // The port file and server.log go to `run_dir` (default: data_dir's parent), so replicas
  // sharing one data directory each get their own.
  static std::unique_ptr<ServerProcess> Start(const std::string& binary, const std::string& data_dir,
                                              const std::vector<std::string>& args = {}, const std::string& run_dir = "");
  ~ServerProcess();

  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  // SIGKILL, then reap.
  void Kill();
  // SIGTERM, then wait up to `timeout_ms`; returns the exit status, or -1 after a timeout
  // (the process is then killed).
  int Terminate(int timeout_ms);
  // Sends `signal` without waiting; Wait() then reaps like Terminate.
  void Signal(int signal);
  int Wait(int timeout_ms);
  bool running() const { return pid_ > 0; }
  int pid() const { return pid_; }
  std::string Log() const;

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  std::string log_path_;
};

// A fresh temporary directory removed by the destructor.
class TempDir {
 public:
  explicit TempDir(const std::string& tag);
  ~TempDir();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace symscan::testing
