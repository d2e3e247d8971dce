// PeakMemoryMb: the process's peak resident set size so far (getrusage), in MiB.
#pragma once

namespace symscan {

double PeakMemoryMb();

}  // namespace symscan
