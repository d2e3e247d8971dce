// TriangleBvh: a bounding-volume hierarchy over a triangle mesh for the scanner simulation
// (nearest ray hit) and for geometric precision (distance from a point to the clean surface).
// Built once; queries are const and thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "engine/core/triangle_mesh.h"

namespace symscan::eval {

struct RayHit {
  double t = 0;            // distance along the unit ray direction
  std::uint32_t face = 0;
};

struct ClosestPoint {
  double distance = 0;
  std::uint32_t face = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

class TriangleBvh {
 public:
  // Keeps a reference to `mesh`, which must outlive the tree and stay unchanged.
  explicit TriangleBvh(const TriangleMesh& mesh);
  // Nearest hit of the ray origin + t * dir (dir unit) with t in (t_min, t_max).
  std::optional<RayHit> Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min = 1e-9,
                                  double t_max = 1e30) const;
  // Closest point of the mesh to q, if one lies within max_distance.
  std::optional<ClosestPoint> Closest(const Eigen::Vector3d& q, double max_distance) const;

 private:
  struct Node {
    Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
    std::uint32_t first = 0, count = 0;  // leaf: faces order_[first, first + count)
    std::uint32_t left = 0, right = 0;   // inner node (count == 0)
  };
  std::uint32_t Build(std::uint32_t first, std::uint32_t count);
  // Depth-first over the nodes `prune` does not cut, calling `leaf` on each of their faces.
  template <class Prune, class Leaf>
  void Traverse(Prune prune, Leaf leaf) const {
    if (nodes_.empty()) return;
    std::uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes_[stack[--top]];
      if (prune(node)) continue;
      if (node.count == 0) {
        stack[top++] = node.left;
        stack[top++] = node.right;
        continue;
      }
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) leaf(order_[i]);
    }
  }
  const TriangleMesh& mesh_;
  std::vector<std::uint32_t> order_;
  std::vector<Eigen::Vector3d> centroid_;
  std::vector<Node> nodes_;
};

}  // namespace symscan::eval
