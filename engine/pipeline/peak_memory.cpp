#include "engine/pipeline/peak_memory.h"

#include <sys/resource.h>

namespace symscan {

double PeakMemoryMb() {
  struct rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux reports KiB
}

}  // namespace symscan
