#include "engine/symmetry/close_instance_gaps.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <unordered_map>

#include <tbb/parallel_for.h>

#include "engine/spatial/kd_tree.h"

namespace symscan {

Status GapClosingOptions::Validate() const {
  if (!(reach_voxels >= 0 && reach_voxels <= 4)) return InvalidArgumentError("GapClosingOptions.reach_voxels must be in [0, 4]");
  if (!(max_offset_res > 0)) return InvalidArgumentError("GapClosingOptions.max_offset_res must be > 0");
  if (!(max_normal_angle_deg > 0 && max_normal_angle_deg <= 90))
    return InvalidArgumentError("GapClosingOptions.max_normal_angle_deg must be in (0, 90]");
  return Status::Ok();
}

StatusOr<GapClosingResult> CloseInstanceGaps(const PointCloud& cloud, double voxel, double epsilon_res,
                                             const GapClosingOptions& options, const std::vector<GapClosingSymmetry>& symmetries,
                                             const std::vector<std::int32_t>& point_symmetry,
                                             const std::vector<std::int32_t>& point_instance, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!(voxel > 0) || !(epsilon_res > 0)) return InvalidArgumentError("CloseInstanceGaps: voxel and epsilon_res must be > 0");
  if (point_symmetry.size() != cloud.size() || point_instance.size() != cloud.size())
    return InvalidArgumentError("CloseInstanceGaps: labels must have one entry per point");
  for (const auto& s : symmetries)
    if (!s.instances || !s.urshape_points)
      return InvalidArgumentError("CloseInstanceGaps: a symmetry lacks its instances or urshape points");
  GapClosingResult result;
  GapClosingStats& stats = result.stats;
  if (options.reach_voxels == 0 || symmetries.empty()) return result;
  const float reach = static_cast<float>(options.reach_voxels * voxel);
  const double max_offset = options.max_offset_res * epsilon_res;
  const double cos_max = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
  const bool normals = cloud.has_normals();
  // Per symmetry: its urshape's points (urshape frame = scan frame) and the inverse maps.
  struct Urshape {
    std::vector<Eigen::Vector3f> positions;
    std::unique_ptr<KdTree> tree;
    std::vector<RigidTransform> inverse;
  };
  std::vector<Urshape> urshapes(symmetries.size());
  tbb::parallel_for(std::size_t{0}, symmetries.size(), [&](std::size_t s) {
    Urshape& u = urshapes[s];
    for (std::uint32_t p : *symmetries[s].urshape_points) u.positions.push_back(cloud.positions[p]);
    if (!u.positions.empty()) u.tree = std::make_unique<KdTree>(u.positions);
    for (const auto& t : *symmetries[s].instances) u.inverse.push_back(t.Inverse());
  });
  // The instances present per grid cell of side `reach`: a point's candidates are those in the
  // 27 cells around it (within 2 reach; the pre-image test below decides).
  const double cell = reach;
  auto key_of = [&](const Eigen::Vector3f& q) {
    const auto c = [&](float v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / cell)) + (1 << 20)) & 0x1FFFFF; };
    return (c(q.x()) << 42) | (c(q.y()) << 21) | c(q.z());
  };
  std::unordered_map<std::uint64_t, std::vector<std::pair<std::int32_t, std::int32_t>>> present;
  for (std::size_t p = 0; p < cloud.size(); ++p) {
    if (point_symmetry[p] < 0) continue;
    auto& v = present[key_of(cloud.positions[p])];
    const std::pair<std::int32_t, std::int32_t> key{point_symmetry[p], point_instance[p]};
    if (std::find(v.begin(), v.end(), key) == v.end()) v.push_back(key);
  }
  constexpr std::int32_t kNone = -1;
  std::vector<std::int32_t> join_symmetry(cloud.size(), kNone), join_instance(cloud.size(), kNone);
  std::vector<char> candidate(cloud.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cloud.size(), 4096), [&](const tbb::blocked_range<std::size_t>& range) {
    if (progress.was_interrupted()) return;
    std::vector<Neighbor> nearest;
    std::vector<std::pair<std::int32_t, std::int32_t>> seen;
    for (std::size_t p = range.begin(); p < range.end(); ++p) {
      if (point_symmetry[p] >= 0) continue;
      seen.clear();
      const Eigen::Vector3f& x0 = cloud.positions[p];
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const Eigen::Vector3f q = x0 + Eigen::Vector3f(dx, dy, dz) * static_cast<float>(cell);
            const auto it = present.find(key_of(q));
            if (it == present.end()) continue;
            for (const auto& key : it->second)
              if (std::find(seen.begin(), seen.end(), key) == seen.end()) seen.push_back(key);
          }
      if (seen.empty()) continue;
      candidate[p] = 1;
      std::sort(seen.begin(), seen.end());
      const Eigen::Vector3d x = cloud.positions[p].cast<double>();
      double best = std::numeric_limits<double>::infinity();
      for (const auto& [s, i] : seen) {
        const Urshape& u = urshapes[static_cast<std::size_t>(s)];
        if (!u.tree || i < 0 || static_cast<std::size_t>(i) >= u.inverse.size()) continue;
        const Eigen::Vector3d q = u.inverse[static_cast<std::size_t>(i)].Apply(x);
        u.tree->Knn(q.cast<float>(), 1, nearest, reach);
        if (nearest.empty()) continue;
        const std::uint32_t up = (*symmetries[static_cast<std::size_t>(s)].urshape_points)[nearest[0].first];
        const double d = std::sqrt(static_cast<double>(nearest[0].second));
        if (d >= best) continue;
        if (normals) {
          const Eigen::Vector3d n_u = cloud.normals[up].cast<double>();
          const Eigen::Vector3d n_p = u.inverse[static_cast<std::size_t>(i)].ApplyToVector(cloud.normals[p].cast<double>());
          if (std::fabs(n_u.dot(n_p)) < cos_max) continue;
          if (std::fabs(n_u.dot(q - cloud.positions[up].cast<double>())) > max_offset) continue;
        }
        best = d;
        join_symmetry[p] = s;
        join_instance[p] = i;
      }
    }
  });
  if (progress.was_interrupted()) return CancelledError("CloseInstanceGaps: cancelled");
  for (std::size_t p = 0; p < cloud.size(); ++p) {
    stats.candidates += candidate[p];
    if (join_symmetry[p] == kNone) continue;
    result.joins.push_back({static_cast<std::uint32_t>(p), join_symmetry[p], join_instance[p]});
    ++stats.added;
  }
  return result;
}

}  // namespace symscan
