#include "tests/eval/triangle_bvh.h"

#include "engine/spatial/closest_point.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace symscan::eval {
namespace {

constexpr std::uint32_t kLeafFaces = 4;

Eigen::Vector3d V(const TriangleMesh& m, std::uint32_t f, int k) {
  return m.vertices[m.faces[f][static_cast<std::size_t>(k)]].cast<double>();
}

// Ray/box slab test: entry distance, or +inf on a miss.
double BoxEntry(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& o,
                const Eigen::Vector3d& inv, double t_max) {
  double t0 = 0, t1 = t_max;
  for (int a = 0; a < 3; ++a) {
    double near = (lo[a] - o[a]) * inv[a], far = (hi[a] - o[a]) * inv[a];
    if (near > far) std::swap(near, far);
    t0 = std::max(t0, near);
    t1 = std::min(t1, far);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0;
}

double BoxDistance(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& q) {
  return (lo - q).cwiseMax(q - hi).cwiseMax(0.0).norm();
}

}  // namespace

TriangleBvh::TriangleBvh(const TriangleMesh& mesh) : mesh_(mesh) {
  const auto n = static_cast<std::uint32_t>(mesh.faces.size());
  order_.resize(n);
  centroid_.resize(n);
  for (std::uint32_t f = 0; f < n; ++f) {
    order_[f] = f;
    centroid_[f] = (V(mesh, f, 0) + V(mesh, f, 1) + V(mesh, f, 2)) / 3.0;
  }
  nodes_.reserve(2 * (n / kLeafFaces + 1));
  if (n > 0) Build(0, n);
}

std::uint32_t TriangleBvh::Build(std::uint32_t first, std::uint32_t count) {
  const auto index = static_cast<std::uint32_t>(nodes_.size());
  nodes_.push_back({});
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  Eigen::Vector3d clo = lo, chi = hi;
  for (std::uint32_t i = first; i < first + count; ++i) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d v = V(mesh_, order_[i], k);
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    clo = clo.cwiseMin(centroid_[order_[i]]);
    chi = chi.cwiseMax(centroid_[order_[i]]);
  }
  nodes_[index].lo = lo;
  nodes_[index].hi = hi;
  if (count <= kLeafFaces) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  int axis = 0;
  (chi - clo).maxCoeff(&axis);
  const std::uint32_t mid = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                   [&](std::uint32_t a, std::uint32_t b) { return centroid_[a][axis] < centroid_[b][axis]; });
  const std::uint32_t left = Build(first, mid - first);
  const std::uint32_t right = Build(mid, first + count - mid);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

std::optional<RayHit> TriangleBvh::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                                             double t_max) const {
  const Eigen::Vector3d inv(1.0 / dir.x(), 1.0 / dir.y(), 1.0 / dir.z());
  std::optional<RayHit> best;
  double best_t = t_max;
  Traverse([&](const Node& node) { return BoxEntry(node.lo, node.hi, origin, inv, best_t) > best_t; },
           [&](std::uint32_t f) {
             // Moeller-Trumbore.
             const Eigen::Vector3d a = V(mesh_, f, 0), e1 = V(mesh_, f, 1) - a, e2 = V(mesh_, f, 2) - a;
             const Eigen::Vector3d p = dir.cross(e2);
             const double det = e1.dot(p);
             if (std::abs(det) < 1e-14) return;
             const double inv_det = 1.0 / det;
             const Eigen::Vector3d s = origin - a;
             const double u = s.dot(p) * inv_det;
             if (u < 0 || u > 1) return;
             const Eigen::Vector3d q = s.cross(e1);
             const double v = dir.dot(q) * inv_det;
             if (v < 0 || u + v > 1) return;
             const double t = e2.dot(q) * inv_det;
             if (t > t_min && t < best_t) {
               best_t = t;
               best = RayHit{t, f};
             }
           });
  return best;
}

std::optional<ClosestPoint> TriangleBvh::Closest(const Eigen::Vector3d& q, double max_distance) const {
  std::optional<ClosestPoint> best;
  double best_d = max_distance;
  Traverse([&](const Node& node) { return BoxDistance(node.lo, node.hi, q) > best_d; },
           [&](std::uint32_t f) {
             const Eigen::Vector3d c = ClosestPointOnTriangle(q, V(mesh_, f, 0), V(mesh_, f, 1), V(mesh_, f, 2));
             const double d = (c - q).norm();
             if (d <= best_d) {
               best_d = d;
               best = ClosestPoint{d, f, c};
             }
           });
  return best;
}

}  // namespace symscan::eval
