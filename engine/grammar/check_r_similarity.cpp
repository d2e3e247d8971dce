#include "engine/grammar/check_r_similarity.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <tuple>
#include <string>

#include <tbb/parallel_for.h>

namespace symscan {

Status RSimilarityOptions::Validate() const {
  if (!(r > 0) || !std::isfinite(r)) return InvalidArgumentError("RSimilarityOptions.r must be finite and > 0");
  if (max_samples < 1) return InvalidArgumentError("RSimilarityOptions.max_samples must be >= 1");
  if (max_candidates < 1) return InvalidArgumentError("RSimilarityOptions.max_candidates must be >= 1");
  return CheckRange("RSimilarityOptions.hysteresis_voxels", hysteresis_voxels, 0, 2);
}

namespace {

// A feature line with a plane through it, and a point on the line: a corner where a second
// line meets it, or the foot of the query point.
struct Anchor {
  Eigen::Vector3d origin;
  Eigen::Matrix3d frame;  // columns: line direction, in-plane normal to it, their cross product
  bool corner = false;
  int angle_bucket = 0;   // corners: the angle between the two lines, in 2 degree steps
  int planes = 0;         // planes through the line (2 = a crease or fold)
  int dihedral_bucket = 0;  // the angle between the first two of them, in 2 degree steps
  int Key() const { return ((corner ? 1 : 0) * 100 + std::min(planes, 3)) * 1000 + dihedral_bucket; }
};

constexpr double kBucketDeg = 2.0;

int AngleBucket(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double angle = std::acos(std::clamp(std::fabs(a.dot(b)), 0.0, 1.0)) * 180.0 / M_PI;
  return static_cast<int>(std::lround(angle / kBucketDeg));
}

Eigen::Matrix3d Frame(const Eigen::Vector3d& d, const Eigen::Vector3d& n) {
  const Eigen::Vector3d e2 = (n - d * d.dot(n)).normalized();
  Eigen::Matrix3d f;
  f.col(0) = d;
  f.col(1) = e2;
  f.col(2) = d.cross(e2);
  return f;
}

// The planes of `g` through `line` (within the tolerances).
std::vector<const LocalPlane*> PlanesThrough(const LocalGeometry& g, const LocalLine& line, double sin_tol,
                                             double tol) {
  std::vector<const LocalPlane*> out;
  for (const LocalPlane& p : g.planes)
    if (std::fabs(p.normal.dot(line.direction)) <= sin_tol && std::fabs(p.normal.dot(line.point - p.point)) <= tol)
      out.push_back(&p);
  return out;
}

// The anchors of the feature line of `g` nearest `y`: one per plane through it (the first only
// when `first_plane_only`), at the corner nearest y where another line meets it, else at y's foot.
std::vector<Anchor> AnchorsNear(const LocalGeometry& g, const Eigen::Vector3d& y, double sin_tol, double tol,
                                bool first_plane_only) {
  std::vector<Anchor> out;
  const LocalLine* nearest = nullptr;
  double best = 1e300;
  for (const LocalLine& l : g.lines) {
    const Eigen::Vector3d v = y - l.point;
    const double d = (v - l.direction * l.direction.dot(v)).norm();
    if (d < best) best = d, nearest = &l;
  }
  if (nearest == nullptr) return out;
  const LocalLine& a = *nearest;
  // The corner: the point of `a` nearest another, non-parallel line that comes within tol of it.
  std::optional<Eigen::Vector3d> corner;
  int bucket = 0;
  double corner_distance = 1e300;
  for (const LocalLine& b : g.lines) {
    if (&b == &a) continue;
    const Eigen::Vector3d n = a.direction.cross(b.direction);
    if (n.norm() <= sin_tol) continue;
    const Eigen::Vector3d w = a.point - b.point;
    if (std::fabs(w.dot(n.normalized())) > tol) continue;  // skew lines
    // Closest point of a to b: solve a.point + s a.dir = b.point + t b.dir.
    const double ab = a.direction.dot(b.direction);
    const double s = (ab * b.direction.dot(w) - a.direction.dot(w)) / (1 - ab * ab);
    const Eigen::Vector3d c = a.point + s * a.direction;
    const double dist = (c - y).norm();
    if (dist < corner_distance) corner_distance = dist, corner = c, bucket = AngleBucket(a.direction, b.direction);
  }
  const Eigen::Vector3d foot = a.point + a.direction * a.direction.dot(y - a.point);
  const std::vector<const LocalPlane*> through = PlanesThrough(g, a, sin_tol, tol);
  for (const LocalPlane* p : through) {
    Anchor anchor;
    anchor.origin = corner ? *corner : foot;
    anchor.frame = Frame(a.direction, p->normal);
    anchor.corner = corner.has_value();
    anchor.angle_bucket = bucket;
    anchor.planes = static_cast<int>(through.size());
    anchor.dihedral_bucket = through.size() >= 2 ? AngleBucket(through[0]->normal, through[1]->normal) : 0;
    out.push_back(anchor);
    if (first_plane_only) break;
  }
  return out;
}

struct ExemplarAnchors {
  std::map<int, std::vector<Anchor>> corners;  // by angle bucket
  std::map<int, std::vector<Anchor>> lines;    // by Anchor::Key()
  // r-neighbourhoods without a feature line whose planes are parallel (a plane, a thin sheet):
  // the distances between their planes, quantised.
  std::set<std::vector<long long>> parallel_planes;
};

// The quantised distances between the planes of `g` when they are all parallel, else nothing.
std::optional<std::vector<long long>> ParallelSeparations(const LocalGeometry& g, double sin_tol, double quantum) {
  if (g.planes.empty()) return std::nullopt;
  const Eigen::Vector3d& n = g.planes[0].normal;
  std::vector<double> offsets;
  for (const LocalPlane& p : g.planes) {
    if (p.normal.cross(n).norm() > sin_tol) return std::nullopt;
    offsets.push_back(n.dot(p.point));
  }
  std::sort(offsets.begin(), offsets.end());
  std::vector<long long> out;
  for (std::size_t k = 1; k < offsets.size(); ++k) out.push_back(std::llround((offsets[k] - offsets[0]) / quantum));
  return out;
}

ExemplarAnchors CollectAnchors(const MeshVoxelGeometry& e, double r, double sin_tol, double tol) {
  ExemplarAnchors out;
  const double near = 0.8660254037844386 * e.voxel_size();
  std::map<std::tuple<long long, long long, long long, int>, bool> seen_corner;
  const double q = 0.25 * e.voxel_size();
  for (std::size_t i = 0; i < e.size(); ++i) {
    const Eigen::Vector3d c = e.Center(i);
    const LocalGeometry g = e.Around(c, near);
    if (g.lines.empty()) {
      const LocalGeometry wide = e.Around(c, r);
      if (wide.lines.empty())
        if (auto sep = ParallelSeparations(wide, sin_tol, 0.25 * e.voxel_size())) out.parallel_planes.insert(*sep);
      continue;
    }
    for (const Anchor& a : AnchorsNear(g, c, sin_tol, tol, /*first_plane_only=*/true)) {
      if (!a.corner) {
        out.lines[a.Key()].push_back(a);
        continue;
      }
      // A corner keeps one anchor per line through it (the frame runs along the line).
      Eigen::Vector3d d = a.frame.col(0);
      for (int k = 0; k < 3; ++k)
        if (std::fabs(d[k]) > 1e-6) {
          if (d[k] < 0) d = -d;
          break;
        }
      const auto key = std::make_tuple(std::llround(a.origin.x() / q), std::llround(a.origin.y() / q),
                                       std::llround(a.origin.z() / q),
                                       a.angle_bucket * 1000000 + std::lround(d.x() * 8) * 10000 +
                                           std::lround(d.y() * 8) * 100 + std::lround(d.z() * 8));
      if (seen_corner.emplace(key, true).second) out.corners[a.angle_bucket].push_back(a);
    }
  }
  return out;
}

// Whether the exemplar's r-ball at T^-1(y) and the shape's at y hold the same geometry under T.
bool SameNeighbourhood(const MeshVoxelGeometry& e, const MeshVoxelGeometry& s, const RigidTransform& T,
                       const Eigen::Vector3d& y, const LocalGeometry& at_y, const LocalGeometry& at_y_wide, double r,
                       double wide) {
  const RigidTransform inverse = T.Inverse();
  const Eigen::Vector3d x = inverse.Apply(y);
  const LocalGeometry at_x = e.Around(x, r);
  if (at_x.empty() || !e.Covers(at_x, T, at_y_wide)) return false;
  return s.Covers(at_y, inverse, e.Around(x, wide));
}

}  // namespace

StatusOr<RSimilarityReport> CheckRSimilarity(const MeshVoxelGeometry& exemplar, const MeshVoxelGeometry& shape,
                                             const RSimilarityOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (std::fabs(exemplar.voxel_size() - shape.voxel_size()) > 1e-12 * exemplar.voxel_size())
    return InvalidArgumentError("CheckRSimilarity: the exemplar's voxels are " + std::to_string(exemplar.voxel_size()) +
                                " and the shape's " + std::to_string(shape.voxel_size()) + "; build both at one size");
  const double sin_tol = std::sin(std::max(exemplar.angle_tolerance_rad(), 1e-3));
  const double tol = std::max(exemplar.offset_tolerance(), shape.offset_tolerance()) * 4;
  const ExemplarAnchors anchors = CollectAnchors(exemplar, options.r, sin_tol, tol);
  if (progress.was_interrupted(30)) return CancelledError("CheckRSimilarity: cancelled");
  RSimilarityReport out;
  const std::size_t n = shape.size();
  const std::size_t stride = std::max<std::size_t>(1, (n + options.max_samples - 1) / options.max_samples);
  std::vector<std::size_t> samples;
  for (std::size_t i = 0; i < n; i += stride) samples.push_back(i);
  out.samples = samples.size();
  const double wide = options.r + options.hysteresis_voxels * exemplar.voxel_size();
  std::vector<char> passed(samples.size(), 0);
  tbb::parallel_for(std::size_t{0}, samples.size(), [&](std::size_t k) {
    if (progress.was_interrupted()) return;
    const Eigen::Vector3d y = shape.Center(samples[k]);
    const LocalGeometry at_y = shape.Around(y, options.r);
    if (at_y.lines.empty()) {
      const auto sep = ParallelSeparations(at_y, sin_tol, 0.25 * exemplar.voxel_size());
      passed[k] = sep && anchors.parallel_planes.count(*sep) > 0;
      return;
    }
    const LocalGeometry at_y_wide = shape.Around(y, wide);
    const std::vector<Anchor> mine = AnchorsNear(at_y, y, sin_tol, tol, /*first_plane_only=*/false);
    // Exemplar anchors of the same kind: corners of the same angle, lines with as many planes
    // at the same dihedral angle (one step of rounding either way).
    std::vector<Anchor> theirs_storage;
    const std::vector<Anchor>* theirs = &theirs_storage;
    if (!mine.empty()) {
      const Anchor& m0 = mine[0];
      for (int b = -1; b <= 1; ++b) {
        const auto& table = m0.corner ? anchors.corners : anchors.lines;
        Anchor probe = m0;
        if (m0.corner) probe.angle_bucket += b; else probe.dihedral_bucket += b;
        const int key = m0.corner ? probe.angle_bucket : probe.Key();
        if (auto it = table.find(key); it != table.end())
          theirs_storage.insert(theirs_storage.end(), it->second.begin(), it->second.end());
      }
    }
    const std::size_t tries = std::min(theirs->size(), options.max_candidates);
    for (std::size_t c = 0; c < tries && !passed[k]; ++c) {
      const Anchor& ex = (*theirs)[c];
      for (const Anchor& m : mine) {
        for (int variant = 0; variant < 8 && !passed[k]; ++variant) {
          Eigen::Matrix3d f = m.frame;
          if (variant & 1) f.col(0) = -f.col(0);
          if (variant & 2) f.col(1) = -f.col(1);
          f.col(2) = f.col(0).cross(f.col(1));
          if (variant & 4) f.col(2) = -f.col(2);  // mirrored
          const Eigen::Matrix3d rotation = f * ex.frame.transpose();
          // Free anchors: the exemplar's foot on its line goes to the sample's foot on its own.
          const RigidTransform T = RigidTransform::Orthonormalized(rotation, m.origin - rotation * ex.origin);
          passed[k] = SameNeighbourhood(exemplar, shape, T, y, at_y, at_y_wide, options.r, wide);
        }
        if (passed[k]) break;
      }
    }
  });
  if (progress.was_interrupted()) return CancelledError("CheckRSimilarity: cancelled");
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (passed[k]) ++out.passed;
    else out.failed_points.push_back(shape.Center(samples[k]));
  }
  out.share = out.samples == 0 ? 1.0 : static_cast<double>(out.passed) / static_cast<double>(out.samples);
  return out;
}

}  // namespace symscan
