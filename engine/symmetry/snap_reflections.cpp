#include "engine/symmetry/snap_reflections.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <spdlog/spdlog.h>

#include "engine/symmetry/verify_instances.h"

namespace symscan {

namespace {

struct Plane {
  Eigen::Vector3d normal;
  double offset = 0;
};

// The mirror plane of a reflection's symmetric part (exact for a pure reflection).
Plane PlaneOf(const RigidTransform& t) {
  const Eigen::Matrix3d s = 0.5 * (t.linear() + t.linear().transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(s);
  Plane p{eig.eigenvectors().col(0).normalized(), 0};
  p.offset = 0.5 * p.normal.dot(t.translation());
  return p;
}

}  // namespace

Status ReflectionSnapOptions::Validate() const {
  if (!(max_angle_deg > 0 && max_angle_deg <= 30)) return InvalidArgumentError("ReflectionSnapOptions.max_angle_deg must be in (0, 30]");
  if (!(max_offset_res > 0) || !std::isfinite(max_offset_res))
    return InvalidArgumentError("ReflectionSnapOptions.max_offset_res must be > 0");
  if (!(tolerance_res > 0) || !std::isfinite(tolerance_res))
    return InvalidArgumentError("ReflectionSnapOptions.tolerance_res must be > 0");
  if (!(min_relative_landing > 0 && min_relative_landing <= 2))
    return InvalidArgumentError("ReflectionSnapOptions.min_relative_landing must be in (0, 2]");
  if (samples < 16) return InvalidArgumentError("ReflectionSnapOptions.samples must be >= 16");
  return Status::Ok();
}

StatusOr<std::size_t> SnapToGlobalReflections(const PointCloud& cloud, double epsilon_res,
                                              double noise, const GlobalReflectionResult& planes,
                                              const ReflectionSnapOptions& options, SymmetryDetection& detection) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!(epsilon_res > 0) || !std::isfinite(epsilon_res))
    return InvalidArgumentError("SnapToGlobalReflections: epsilon_res must be > 0");
  if (!options.enabled || planes.planes.empty() || detection.symmetries.empty()) return std::size_t{0};
  if (detection.point_symmetry.size() != cloud.size() || detection.point_instance.size() != cloud.size())
    return InvalidArgumentError("SnapToGlobalReflections: the detection's labels do not match the cloud");
  const double cos_max = std::cos(options.max_angle_deg * M_PI / 180.0);
  const double max_offset = options.max_offset_res * epsilon_res;
  const double tol = options.tolerance_res * epsilon_res + 2 * std::max(0.0, noise);
  // Per symmetry and instance, the plane it may snap to (-1: none).
  std::vector<std::vector<int>> target(detection.symmetries.size());
  bool any = false;
  for (std::size_t s = 0; s < detection.symmetries.size(); ++s) {
    const auto& inst = detection.symmetries[s].instances;
    target[s].assign(inst.size(), -1);
    for (std::size_t i = 1; i < inst.size(); ++i) {
      if (!inst[i].is_reflection()) continue;
      const Plane p = PlaneOf(inst[i]);
      for (std::size_t k = 0; k < planes.planes.size() && target[s][i] < 0; ++k) {
        const GlobalReflection& g = planes.planes[k];
        if (g.axial) continue;
        const double c = p.normal.dot(g.normal);
        const double offset = c < 0 ? -p.offset : p.offset;
        if (std::abs(c) >= cos_max && std::abs(offset - g.offset) <= max_offset) target[s][i] = static_cast<int>(k), any = true;
      }
    }
  }
  if (!any) return std::size_t{0};
  std::vector<std::vector<std::vector<std::uint32_t>>> points(detection.symmetries.size());
  for (std::size_t s = 0; s < target.size(); ++s) points[s].resize(target[s].size());
  for (std::size_t p = 0; p < cloud.size(); ++p) {
    const std::int32_t s = detection.point_symmetry[p], i = detection.point_instance[p];
    if (s < 0 || i < 0 || static_cast<std::size_t>(s) >= target.size()) continue;
    if (static_cast<std::size_t>(i) < target[s].size() && target[s][i] >= 0) points[s][i].push_back(static_cast<std::uint32_t>(p));
  }
  std::size_t snapped = 0;
  for (std::size_t s = 0; s < target.size(); ++s) {
    if (std::none_of(target[s].begin(), target[s].end(), [](int k) { return k >= 0; })) continue;
    // Landing is measured on the urshape: a map that carries a window onto its neighbour's
    // place still lands on the scan.
    std::vector<Eigen::Vector3f> urshape;
    for (std::uint32_t p : detection.symmetries[s].urshape_points) urshape.push_back(cloud.positions[p]);
    if (urshape.empty()) continue;
    const KdTree on_urshape(urshape);
    for (std::size_t i = 1; i < target[s].size(); ++i) {
      if (target[s][i] < 0 || points[s][i].empty()) continue;
      const GlobalReflection& g = planes.planes[static_cast<std::size_t>(target[s][i])];
      const RigidTransform mirror = RigidTransform::PlaneReflection(g.normal, g.offset);
      RigidTransform& t = detection.symmetries[s].instances[i];
      const double now = LandingShare(cloud, on_urshape, points[s][i], t.Inverse(), tol, options.samples);
      const double then = LandingShare(cloud, on_urshape, points[s][i], mirror, tol, options.samples);
      spdlog::debug("detect: symmetry {} instance {}: global plane {} lands {:.3f} of its points, its own map {:.3f}{}", s, i,
                    target[s][i], then, now, then > 0 && then >= options.min_relative_landing * now ? " (snapped)" : "");
      if (then <= 0 || then < options.min_relative_landing * now) continue;
      t = mirror;
      ++snapped;
    }
  }
  return snapped;
}

}  // namespace symscan
