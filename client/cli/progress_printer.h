// ProgressPrinter: renders engine progress on stderr: a redrawn bar on a TTY, plain
// "stage: N%" lines (every 10%) otherwise, so logs stay readable.
#pragma once

#include <string>

namespace symscan::cli {

class ProgressPrinter {
 public:
  ProgressPrinter();
  void operator()(const std::string& stage, int percent);
  void Finish();

 private:
  bool tty_;
  std::string stage_;
  int last_ = -1;
};

}  // namespace symscan::cli
