// The job store's coordination cost: part 4 of `symscan-bench service` (coordination_bench.cpp).
#pragma once

#include <string>

namespace symscan::bench {

// `postgres_url` empty = PostgreSQL rows skipped. `points`: the reference job's scan size.
int RunCoordinationBench(const std::string& postgres_url, const std::string& work_dir, int points, int jobs);

}  // namespace symscan::bench
