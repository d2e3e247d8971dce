// KdTree: 3D nearest-neighbour and radius queries over a fixed set of float points
// (nanoflann inside; the header stays free of it). Queries are const and thread-safe.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace symscan {

// One query result: point index and squared distance.
using Neighbor = std::pair<std::uint32_t, float>;

class KdTree {
 public:
  // Keeps a reference to `points`, which must outlive the tree and stay unchanged.
  // `leaf_size`: points per leaf (>= 1). Queries return the same points for any leaf size,
  // in an order that depends on it; sums over them then differ in the last bits, and the line
  // features, whose thresholds such bits can tip, keep the default.
  explicit KdTree(const std::vector<Eigen::Vector3f>& points, std::size_t leaf_size = kDefaultLeafSize);
  static constexpr std::size_t kDefaultLeafSize = 16;
  // For trees that serve radius queries of tens to hundreds of points (validation's plane
  // fits): wider leaves mean fewer nodes visited per query (docs/stages/validation.md).
  static constexpr std::size_t kWideLeafSize = 32;
  ~KdTree();
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  std::size_t size() const;
  const std::vector<Eigen::Vector3f>& points() const { return points_; }

  // The k nearest points to q (including q itself if it is in the set), nearest first. With a
  // finite `max_radius`, only points closer than it: fewer than k when there are not enough,
  // and a query far from every point returns early instead of searching the whole tree.
  void Knn(const Eigen::Vector3f& q, std::size_t k, std::vector<Neighbor>& out,
           float max_radius = std::numeric_limits<float>::infinity()) const;
  // All points within `radius` of q; sorted by distance when `sorted`.
  void Radius(const Eigen::Vector3f& q, float radius, std::vector<Neighbor>& out, bool sorted = false) const;
  // How many points within `radius` of q pass `accept`, counted up to `limit` (the search stops
  // there: "does the sphere hold at least `limit` such points" costs a few leaves where it does).
  std::size_t CountWithin(const Eigen::Vector3f& q, float radius, std::size_t limit,
                          const std::function<bool(std::uint32_t)>& accept) const;

 private:
  const std::vector<Eigen::Vector3f>& points_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace symscan
