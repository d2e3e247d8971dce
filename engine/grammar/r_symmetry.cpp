#include "engine/grammar/r_symmetry.h"

#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

#include <tbb/parallel_for.h>

namespace symscan {

Status RSymmetryOptions::Validate() const {
  if (!(r > 0) || !std::isfinite(r))
    return InvalidArgumentError("RSymmetryOptions.r must be finite and > 0, got " + std::to_string(r));
  SYMSCAN_RETURN_IF_ERROR(CheckRange("RSymmetryOptions.comparison_radius_voxels", comparison_radius_voxels, 1e-6, 4));
  SYMSCAN_RETURN_IF_ERROR(CheckRange("RSymmetryOptions.hysteresis_voxels", hysteresis_voxels, 0, 2));
  return Status::Ok();
}

std::vector<std::uint8_t> ErodeOnVoxelGraph(const MeshVoxelGeometry& geometry, const std::vector<std::uint8_t>& in,
                                            double radius) {
  const std::size_t n = geometry.size();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  using Entry = std::pair<double, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
  for (std::size_t i = 0; i < n; ++i)
    if (!in[i]) dist[i] = 0, queue.emplace(0.0, static_cast<std::uint32_t>(i));
  const double h = geometry.voxel_size();
  // A voxel exactly r away holds a point of N_r(x): the bound is inclusive, up to rounding.
  const double limit = radius * (1 + 1e-9);
  while (!queue.empty()) {
    const auto [d, i] = queue.top();
    queue.pop();
    if (d > dist[i]) continue;
    const Eigen::Vector3i& vi = geometry.voxel(i);
    for (const std::uint32_t* it = geometry.NeighboursBegin(i); it != geometry.NeighboursEnd(i); ++it) {
      const double nd = d + h * (geometry.voxel(*it) - vi).cast<double>().norm();
      if (nd > limit || nd >= dist[*it]) continue;
      dist[*it] = nd;
      queue.emplace(nd, *it);
    }
  }
  std::vector<std::uint8_t> out(n, 0);
  for (std::size_t i = 0; i < n; ++i) out[i] = in[i] && !(dist[i] <= limit);
  return out;
}

StatusOr<RSymmetrySolver> RSymmetrySolver::Create(const MeshVoxelGeometry& geometry, const RSymmetryOptions& options,
                                                  Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  RSymmetrySolver solver(geometry, options);
  const std::size_t n = geometry.size();
  solver.near_.resize(n);
  solver.wide_.resize(n);
  const double h = geometry.voxel_size();
  const double near_r = options.comparison_radius_voxels * h;
  const double wide_r = (options.comparison_radius_voxels + options.hysteresis_voxels) * h;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& range) {
    if (progress.was_interrupted()) return;
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Eigen::Vector3d c = geometry.Center(i);
      solver.near_[i] = geometry.Around(c, near_r);
      solver.wide_[i] = geometry.Around(c, wide_r);
    }
  });
  if (progress.was_interrupted()) return CancelledError("RSymmetrySolver: cancelled");
  return solver;
}

StatusOr<RSymmetry> RSymmetrySolver::Compute(const RigidTransform& T, Progress& progress) const {
  const MeshVoxelGeometry& g = *geometry_;
  const std::size_t n = g.size();
  const double h = g.voxel_size();
  const double near_r = options_.comparison_radius_voxels * h;
  const double wide_r = (options_.comparison_radius_voxels + options_.hysteresis_voxels) * h;
  const RigidTransform inverse = T.Inverse();
  RSymmetry out;
  out.symmetric.assign(n, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& range) {
    if (progress.was_interrupted()) return;
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Eigen::Vector3d image = T.Apply(g.Center(i));
      const LocalGeometry there_near = g.Around(image, near_r);
      if (there_near.empty()) continue;  // T maps the voxel off the surface
      if (!g.Covers(near_[i], T, g.Around(image, wide_r))) continue;
      if (!g.Covers(there_near, inverse, wide_[i])) continue;
      out.symmetric[i] = 1;
    }
  });
  if (progress.was_interrupted()) return CancelledError("ComputeRSymmetry: cancelled");
  out.r_symmetric = ErodeOnVoxelGraph(g, out.symmetric, options_.r);
  for (std::size_t i = 0; i < n; ++i) out.symmetric_count += out.symmetric[i], out.r_symmetric_count += out.r_symmetric[i];
  return out;
}

StatusOr<RSymmetry> ComputeRSymmetry(const MeshVoxelGeometry& geometry, const RigidTransform& T,
                                     const RSymmetryOptions& options, Progress& progress) {
  SYMSCAN_ASSIGN_OR_RETURN(auto solver, RSymmetrySolver::Create(geometry, options, progress));
  return solver.Compute(T, progress);
}

}  // namespace symscan
