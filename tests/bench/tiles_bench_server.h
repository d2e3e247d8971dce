// The server half of `symscan-bench tiles`: a tiled detect job on K symscan-server replicas
// that share a store (PostgreSQL for K > 1; SQLite for K = 1) and one data directory,
// submitted over loopback with the SDK, its result fetched as `symscan results` does.
#pragma once

#include <string>

#include "engine/core/status.h"

namespace symscan::bench {

struct ServerTiledRun {
  std::string result_dir;  // the fetched output (result.json, labels.ply, urshapes)
  double wall_s = 0;       // submit to succeeded (upload not counted)
  std::string report;      // per replica: CPU seconds and the tile jobs it ran
};

StatusOr<ServerTiledRun> RunTiledOnServers(const std::string& input, double tile_size, int replicas, const std::string& store_url,
                                           const std::string& work_dir, int threads_per_job);

}  // namespace symscan::bench
