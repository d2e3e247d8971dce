#include "engine/symmetry/align_on_scan.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "engine/spatial/sparse_voxel_grid.h"

namespace symscan {

namespace {
constexpr int kCandidates = 8;  // scan points considered per sample
}  // namespace

Status ScanAlignmentOptions::Validate() const {
  if (iterations < 1) return InvalidArgumentError("ScanAlignmentOptions.iterations must be >= 1");
  if (!(reach > 0) || !std::isfinite(reach)) return InvalidArgumentError("ScanAlignmentOptions.reach must be > 0");
  if (!(max_normal_angle_deg > 0 && max_normal_angle_deg <= 180))
    return InvalidArgumentError("ScanAlignmentOptions.max_normal_angle_deg must be in (0, 180]");
  if (min_pairs < 6) return InvalidArgumentError("ScanAlignmentOptions.min_pairs must be >= 6");
  return Status::Ok();
}

std::vector<ScanSample> AlignmentSamples(const PointCloud& cloud, const std::vector<std::uint32_t>& points, double voxel,
                                         std::size_t cap) {
  if (!cloud.has_normals() || points.empty() || !(voxel > 0) || cap == 0) return {};
  struct Cell {
    Eigen::Vector3d position = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
    std::size_t count = 0;
    std::uint32_t sample = 0;
    double best = std::numeric_limits<double>::infinity();
  };
  SparseVoxelGrid grid(voxel, -1);
  std::vector<Cell> cells;
  for (std::uint32_t i : points) {
    const Eigen::Vector3i k = grid.IndexOf(cloud.positions[i].cast<double>());
    std::int32_t slot = grid.Get(k);
    if (slot < 0) {
      slot = static_cast<std::int32_t>(cells.size());
      grid.Set(k, slot);
      cells.emplace_back();
    }
    Cell& c = cells[static_cast<std::size_t>(slot)];
    c.position += cloud.positions[i].cast<double>();
    c.normal += cloud.normals[i].cast<double>();
    ++c.count;
  }
  for (std::uint32_t i : points) {
    Cell& c = cells[static_cast<std::size_t>(grid.Get(grid.IndexOf(cloud.positions[i].cast<double>())))];
    const double d = (cloud.positions[i].cast<double>() - c.position / static_cast<double>(c.count)).squaredNorm();
    if (d < c.best) c.best = d, c.sample = i;
  }
  std::vector<std::size_t> edges, flat;
  for (std::size_t v = 0; v < cells.size(); ++v)
    (cells[v].normal.norm() >= kFlatNormalLength * static_cast<double>(cells[v].count) ? flat : edges).push_back(v);
  std::vector<std::size_t> use;
  if (edges.size() > cap) {
    for (std::size_t k = 0; k < cap; ++k) use.push_back(edges[k * edges.size() / cap]);
  } else {
    use = edges;
    const std::size_t room = std::min(cap - edges.size(), flat.size());
    for (std::size_t k = 0; k < room; ++k) use.push_back(flat[k * flat.size() / room]);
  }
  std::vector<ScanSample> out;
  out.reserve(use.size());
  for (std::size_t v : use)
    out.push_back({cloud.positions[cells[v].sample].cast<double>(), cloud.normals[cells[v].sample].cast<double>()});
  return out;
}

StatusOr<std::optional<RigidTransform>> AlignOnScan(const PointCloud& cloud, const KdTree& tree,
                                                     const std::vector<ScanSample>& samples, const RigidTransform& initial,
                                                     const ScanAlignmentOptions& options) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!cloud.has_normals()) return FailedPreconditionError("AlignOnScan: the scan has no normals");
  if (tree.size() != cloud.size()) return InvalidArgumentError("AlignOnScan: the tree does not index the scan");
  if (samples.size() < options.min_pairs) return std::optional<RigidTransform>{};
  const double cos_max = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
  RigidTransform T = initial;
  std::vector<Neighbor> nb;
  for (int it = 0; it < options.iterations; ++it) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const ScanSample& s : samples) c += T.Apply(s.position);
    c /= static_cast<double>(samples.size());
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    std::size_t pairs = 0;
    for (const ScanSample& s : samples) {
      const Eigen::Vector3d q = T.Apply(s.position);
      // The nearest of a few scan points whose normal agrees: near an edge the nearest point
      // can lie on the other face.
      // (Usually the nearest agrees: the other candidates are looked up only when it does not.)
      const Eigen::Vector3d nq = T.ApplyToVector(s.normal);
      const Neighbor* pick = nullptr;
      for (int k : {1, kCandidates}) {
        tree.Knn(q.cast<float>(), k, nb, static_cast<float>(options.reach));
        for (const Neighbor& x : nb)
          if (cloud.normals[x.first].cast<double>().dot(nq) >= cos_max) {
            pick = &x;
            break;
          }
        if (pick != nullptr || nb.empty()) break;
      }
      if (pick == nullptr) continue;
      const Eigen::Vector3d n = cloud.normals[pick->first].cast<double>();
      const double r = n.dot(cloud.positions[pick->first].cast<double>() - q);
      Eigen::Matrix<double, 6, 1> j;
      j << (q - c).cross(n), n;
      A += j * j.transpose();
      b += j * r;
      ++pairs;
    }
    if (pairs < options.min_pairs) return std::optional<RigidTransform>{};
    // Directions no pair constrains (the slide along a plane) get a small regularisation.
    A += 1e-6 * std::max(A.trace(), 1e-30) * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
    if (!x.allFinite()) return std::optional<RigidTransform>{};
    const Eigen::Vector3d w = x.head<3>();
    const double angle = w.norm();
    const Eigen::Matrix3d R = angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    T = RigidTransform::Orthonormalized(R, c - R * c + x.tail<3>()) * T;  // x' = R (x - c) + c + t
    if (x.tail<3>().norm() < 1e-4 * options.reach && angle < 1e-5) break;
  }
  return std::optional<RigidTransform>{T};
}

}  // namespace symscan
