#include "engine/pipeline/line_fragmentation_probe.h"

#include <cmath>

#include "engine/preprocess/smooth_normals.h"

namespace symscan {

Status LineProbeOptions::Validate() const {
  if (!(block_feat >= 5) || !std::isfinite(block_feat)) return InvalidArgumentError("LineProbeOptions.block_feat must be >= 5");
  if (!(fraction > 0 && fraction <= 1)) return InvalidArgumentError("LineProbeOptions.fraction must be in (0, 1]");
  if (!(smoothing_sigma > 0) || !std::isfinite(smoothing_sigma)) return InvalidArgumentError("LineProbeOptions.smoothing_sigma must be > 0");
  if (smoothing_neighbors < 4 || smoothing_neighbors > 1000) return InvalidArgumentError("LineProbeOptions.smoothing_neighbors must be in [4, 1000]");
  return lines.Validate();
}

namespace {

// Whether block (x, y, z) is probed: a hash of the seed and the block, for any thread count.
bool Probed(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed, double fraction) {
  std::uint64_t h = seed * 0x9E3779B97F4A7C15ull;
  for (std::int64_t v : {x, y, z}) {
    h ^= static_cast<std::uint64_t>(v) + 0xBF58476D1CE4E5B9ull + (h << 6) + (h >> 2);
    h ^= h >> 31;
    h *= 0x94D049BB133111EBull;
  }
  h ^= h >> 29;
  return static_cast<double>(h >> 11) * 0x1.0p-53 < fraction;
}

}  // namespace

StatusOr<LineProbeResult> ProbeLineFragmentation(const PointCloud& cloud, const LineProbeOptions& options,
                                                 Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!cloud.has_normals()) return FailedPreconditionError("ProbeLineFragmentation: the cloud has no normals");
  LineProbeResult result;
  if (cloud.empty()) return result;
  const double block = options.block_feat * options.lines.epsilon_feat;
  // Everything the extraction reads for a seed inside a block: it moves up to max_move, and
  // its line search another max_move, each read within the window radius.
  const double margin = (2 * options.lines.max_move + options.lines.window_radius_sigmas) * options.lines.epsilon_feat;
  const Eigen::Vector3d origin = ComputeBounds(cloud.positions).min.cast<double>();
  PointCloud sub;
  sub.origin = cloud.origin;
  for (std::size_t p = 0; p < cloud.size(); ++p) {
    const Eigen::Vector3d u = (cloud.positions[p].cast<double>() - origin) / block;
    std::int64_t k[3];
    int lo[3], hi[3];
    for (int d = 0; d < 3; ++d) {
      k[d] = static_cast<std::int64_t>(std::floor(u[d]));
      const double f = (u[d] - static_cast<double>(k[d])) * block;
      lo[d] = f < margin ? -1 : 0;
      hi[d] = f > block - margin ? 1 : 0;
    }
    const bool inside = Probed(k[0], k[1], k[2], options.seed, options.fraction);
    bool near = inside;
    for (int dx = lo[0]; dx <= hi[0] && !near; ++dx)
      for (int dy = lo[1]; dy <= hi[1] && !near; ++dy)
        for (int dz = lo[2]; dz <= hi[2] && !near; ++dz)
          near = Probed(k[0] + dx, k[1] + dy, k[2] + dz, options.seed, options.fraction);
    if (!near) continue;
    sub.positions.push_back(cloud.positions[p]);
    sub.normals.push_back(cloud.normals[p]);
    result.probed_points += inside ? 1 : 0;
  }
  if (sub.empty()) return result;
  const KdTree tree(sub.positions);
  SYMSCAN_ASSIGN_OR_RETURN(auto smoothed, SmoothNormals(sub, tree, {.sigma = options.smoothing_sigma,
                                                                    .max_neighbors = options.smoothing_neighbors,
                                                                    .max_angle_deg = options.smoothing_max_angle}, progress));
  sub.normals = std::move(smoothed);
  SYMSCAN_ASSIGN_OR_RETURN(auto lines, ExtractMlsLineFeatures(sub, tree, options.lines, progress));
  // Samples inside the probed blocks (by the block of the sample itself).
  std::vector<LineSample> kept;
  for (const LineSample& s : lines.samples) {
    const Eigen::Vector3d u = (s.position.cast<double>() - origin) / block;
    if (Probed(static_cast<std::int64_t>(std::floor(u.x())), static_cast<std::int64_t>(std::floor(u.y())),
               static_cast<std::int64_t>(std::floor(u.z())), options.seed, options.fraction))
      kept.push_back(s);
  }
  result.samples = kept.size();
  if (kept.empty()) return result;
  SYMSCAN_ASSIGN_OR_RETURN(auto graph, BuildFeatureGraph(kept, options.graph, progress));
  result.clusters = graph.clusters.size();
  return result;
}

}  // namespace symscan
