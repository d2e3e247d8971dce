#include "client/cli/progress_printer.h"

#include <unistd.h>

#include <cstdio>

namespace symscan::cli {

ProgressPrinter::ProgressPrinter() : tty_(isatty(STDERR_FILENO) != 0) {}

void ProgressPrinter::operator()(const std::string& stage, int percent) {
  if (stage != stage_) {
    if (tty_ && !stage_.empty()) std::fputc('\n', stderr);
    stage_ = stage;
    last_ = -1;
  }
  if (tty_) {
    const int width = 30, filled = percent * width / 100;
    std::fprintf(stderr, "\r%-20s [%.*s%*s] %3d%%", stage.c_str(), filled, "##############################",
                 width - filled, "", percent);
    std::fflush(stderr);
  } else if (percent / 10 != last_ / 10 || percent == 100) {
    if (percent == 100 && last_ == 100) return;
    std::fprintf(stderr, "%s: %d%%\n", stage.c_str(), percent);
  }
  last_ = percent;
}

void ProgressPrinter::Finish() {
  if (tty_ && !stage_.empty()) std::fputc('\n', stderr);
  stage_.clear();
}

}  // namespace symscan::cli
