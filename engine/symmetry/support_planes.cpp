#include "engine/symmetry/support_planes.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Eigenvalues>
#include <tbb/parallel_for.h>

#include "engine/symmetry/align_on_scan.h"

namespace symscan {

namespace {

bool IndexLess(const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
  if (a.x() != b.x()) return a.x() < b.x();
  if (a.y() != b.y()) return a.y() < b.y();
  return a.z() < b.z();
}

struct CellSummary {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // of the plane fitted to its 3x3x3 block, unit
  bool flat = false;
};

struct CellMoments {
  double count = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();  // relative to the cell's corner
  Eigen::Matrix3d sum_xx = Eigen::Matrix3d::Zero();
};

// Each cell's centroid and the plane of the points in its 3x3x3 block of cells. A block, not
// the points' own normals: near a station a scanner's rings lie closer together along the ring
// than across, and a normal estimated from the nearest points there can lie anywhere around the
// ring's direction. Flat: the block's points spread along its normal by at most `flat_spread`.
std::vector<CellSummary> SummariseCells(const PointCloud& cloud, const PointCells& cells, double flat_spread) {
  const std::size_t nc = cells.cells();
  std::vector<CellMoments> m(nc);
  tbb::parallel_for(std::size_t{0}, nc, [&](std::size_t c) {
    const Eigen::Vector3d corner = cells.index[c].cast<double>() * cells.size;
    for (std::uint32_t k = cells.start[c]; k < cells.start[c + 1]; ++k) {
      const Eigen::Vector3d x = cloud.positions[cells.order[k]].cast<double>() - corner;
      m[c].count += 1;
      m[c].sum += x;
      m[c].sum_xx += x * x.transpose();
    }
  });
  std::vector<CellSummary> out(nc);
  tbb::parallel_for(std::size_t{0}, nc, [&](std::size_t c) {
    const Eigen::Vector3i at = cells.index[c];
    double n = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d sum_xx = Eigen::Matrix3d::Zero();
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const Eigen::Vector3i d(dx, dy, dz);
          const std::int32_t q = cells.grid.Get(at + d);
          if (q < 0) continue;
          // Moments about q's corner, moved to c's: x + o with o = d x cell.
          const CellMoments& mq = m[static_cast<std::size_t>(q)];
          const Eigen::Vector3d o = d.cast<double>() * cells.size;
          n += mq.count;
          sum += mq.sum + mq.count * o;
          sum_xx += mq.sum_xx + mq.sum * o.transpose() + o * mq.sum.transpose() + mq.count * o * o.transpose();
        }
    out[c].centroid = m[c].sum / m[c].count + at.cast<double>() * cells.size;
    if (n < 6) return;
    const Eigen::Vector3d mean = sum / n;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(sum_xx / n - mean * mean.transpose());
    out[c].normal = eig.eigenvectors().col(0).normalized();
    out[c].flat = std::sqrt(std::max(0.0, eig.eigenvalues()[0])) <= flat_spread;
  });
  return out;
}

// A planar region's running plane, refitted whenever the region has doubled: the least-squares
// plane of its cells' centroids once they spread in two directions (a mean of cell normals
// tilts by a fraction of a degree, which is several eps_res across a wall), else the mean of
// their normals (signs aligned to the seed's) through their mean centroid.
struct RegionPlane {
  Eigen::Vector3d sum_n = Eigen::Vector3d::Zero(), sum_x = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_xx = Eigen::Matrix3d::Zero();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // the seed's centroid (numerical stability)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(), point = Eigen::Vector3d::Zero();
  std::size_t count = 0, fitted_at = 0;
  void Add(const CellSummary& s) {
    if (count == 0) origin = s.centroid;
    sum_n += s.normal.dot(count == 0 ? s.normal : normal) < 0 ? -s.normal : s.normal;
    const Eigen::Vector3d x = s.centroid - origin;
    sum_x += x;
    sum_xx += x * x.transpose();
    ++count;
    if (count == 1 || count >= 2 * fitted_at) Refit();
  }
  void Refit() {
    const double n = static_cast<double>(count);
    const Eigen::Vector3d mean = sum_x / n;
    const Eigen::Vector3d mean_normal = sum_n.normalized();
    normal = mean_normal;
    point = origin + mean;
    fitted_at = count;
    if (count < 8) return;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(sum_xx / n - mean * mean.transpose());
    const Eigen::Vector3d l = eig.eigenvalues();  // ascending
    if (!(l[1] > 16 * std::max(l[0], 0.0))) return;
    const Eigen::Vector3d fit = eig.eigenvectors().col(0);
    normal = fit.dot(mean_normal) < 0 ? Eigen::Vector3d(-fit) : fit;
  }
};

}  // namespace

PointCells BuildPointCells(const std::vector<Eigen::Vector3f>& positions, double cell) {
  PointCells out;
  out.size = cell;
  out.grid = SparseVoxelGrid(cell, -1);
  const std::size_t n = positions.size();
  std::vector<Eigen::Vector3i> key(n);
  for (std::size_t i = 0; i < n; ++i) key[i] = out.grid.IndexOf(positions[i].cast<double>());
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return IndexLess(key[a], key[b]); });
  out.cell_of.assign(n, -1);
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t p = order[k];
    if (k == 0 || key[p] != key[order[k - 1]]) {
      out.start.push_back(static_cast<std::uint32_t>(k));
      out.index.push_back(key[p]);
      out.grid.Set(key[p], static_cast<std::int32_t>(out.index.size() - 1));
    }
    out.cell_of[p] = static_cast<std::int32_t>(out.index.size() - 1);
  }
  out.start.push_back(static_cast<std::uint32_t>(n));
  out.order = std::move(order);
  return out;
}

Status SupportPlaneOptions::Validate() const {
  if (!(cell_res > 0) || !std::isfinite(cell_res)) return InvalidArgumentError("SupportPlaneOptions.cell_res must be > 0");
  if (!(max_angle_deg > 0 && max_angle_deg <= 45))
    return InvalidArgumentError("SupportPlaneOptions.max_angle_deg must be in (0, 45]");
  if (!(max_offset_res > 0) || !std::isfinite(max_offset_res))
    return InvalidArgumentError("SupportPlaneOptions.max_offset_res must be > 0");
  SYMSCAN_RETURN_IF_ERROR(CheckRange("SupportPlaneOptions.reach_cells", reach_cells, 1, 3));
  if (!(min_area_fraction > 0 && min_area_fraction <= 1))
    return InvalidArgumentError("SupportPlaneOptions.min_area_fraction must be in (0, 1]");
  return Status::Ok();
}

StatusOr<SupportPlanes> FindSupportPlanes(const PointCloud& cloud, const PointCells& cells, double epsilon_res,
                                          double noise, const SupportPlaneOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!(epsilon_res > 0) || !std::isfinite(epsilon_res)) return InvalidArgumentError("FindSupportPlanes: epsilon_res must be > 0");
  if (!cloud.has_normals()) return FailedPreconditionError("FindSupportPlanes: the scan has no normals");
  if (cells.cell_of.size() != cloud.size()) return InvalidArgumentError("FindSupportPlanes: the cells are not over this scan");
  const double cos_max = std::cos(options.max_angle_deg * M_PI / 180.0);
  const double tol = options.max_offset_res * epsilon_res + 3.0 * std::max(0.0, noise);
  const std::vector<CellSummary> summary = SummariseCells(cloud, cells, 0.25 * epsilon_res + 2.0 * std::max(0.0, noise));
  const std::size_t nc = cells.cells();
  std::vector<std::int32_t> region(nc, -1);
  std::vector<RegionPlane> planes;
  std::vector<std::uint32_t> queue;
  for (std::size_t seed = 0; seed < nc; ++seed) {
    if (!summary[seed].flat || region[seed] >= 0) continue;
    if ((seed & 1023) == 0 && progress.was_interrupted())
      return CancelledError("FindSupportPlanes: cancelled");
    const std::int32_t id = static_cast<std::int32_t>(planes.size());
    planes.emplace_back();
    RegionPlane& plane = planes.back();
    region[seed] = id;
    plane.Add(summary[seed]);
    queue.assign(1, static_cast<std::uint32_t>(seed));
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const Eigen::Vector3i at = cells.index[queue[head]];
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const std::int32_t q = cells.grid.Get(at + Eigen::Vector3i(dx, dy, dz));
            if (q < 0 || region[q] >= 0 || !summary[q].flat) continue;
            const CellSummary& s = summary[q];
            if (std::abs(s.normal.dot(plane.normal)) < cos_max) continue;
            if (std::abs(plane.normal.dot(s.centroid - plane.point)) > tol) continue;
            region[q] = id;
            plane.Add(s);
            queue.push_back(static_cast<std::uint32_t>(q));
          }
    }
    plane.Refit();
  }
  SupportPlanes out;
  out.regions = planes.size();
  out.on_support.assign(cloud.size(), 0);
  const double min_cells = options.min_area_fraction * static_cast<double>(nc);
  std::vector<std::int32_t> support_id(planes.size(), -1);
  for (std::size_t r = 0; r < planes.size(); ++r) {
    if (static_cast<double>(planes[r].count) < min_cells) continue;
    support_id[r] = static_cast<std::int32_t>(out.planes.size());
    out.planes.push_back({planes[r].normal, planes[r].point, planes[r].count, 0});
  }
  if (out.planes.empty()) return out;
  auto on_plane = [&](std::uint32_t p, const SupportPlane& s) {
    const Eigen::Vector3d x = cloud.positions[p].cast<double>();
    return std::abs(s.normal.dot(x - s.point)) <= tol;
  };
  for (std::size_t c = 0; c < nc; ++c) {
    if ((c & 4095) == 0 && progress.was_interrupted())
      return CancelledError("FindSupportPlanes: cancelled");
    // The support planes of the cells within reach_cells steps (the cell's own first).
    std::int32_t near[8];
    int count = 0;
    const Eigen::Vector3i at = cells.index[c];
    const int reach = options.reach_cells;
    for (int dx = -reach; dx <= reach && count < 8; ++dx)
      for (int dy = -reach; dy <= reach && count < 8; ++dy)
        for (int dz = -reach; dz <= reach && count < 8; ++dz) {
          const std::int32_t q = cells.grid.Get(at + Eigen::Vector3i(dx, dy, dz));
          if (q < 0 || region[q] < 0 || support_id[region[q]] < 0) continue;
          const std::int32_t s = support_id[region[q]];
          if (std::find(near, near + count, s) == near + count) near[count++] = s;
        }
    if (count == 0) continue;
    for (std::uint32_t k = cells.start[c]; k < cells.start[c + 1]; ++k) {
      const std::uint32_t p = cells.order[k];
      for (int i = 0; i < count; ++i) {
        SupportPlane& s = out.planes[static_cast<std::size_t>(near[i])];
        if (!on_plane(p, s)) continue;
        out.on_support[p] = 1;
        ++s.points;
        ++out.support_points;
        break;
      }
    }
  }
  std::stable_sort(out.planes.begin(), out.planes.end(), [](const SupportPlane& a, const SupportPlane& b) { return a.cells > b.cells; });
  return out;
}

}  // namespace symscan
