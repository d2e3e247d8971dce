// NeighborTable: the k nearest neighbours of every point of a KdTree's set (the point itself
// included, nearest first), found once for the stages that query the same neighbourhoods:
// normal estimation, normal orientation and mean curvature each ask for the 16 (or 9) nearest
// of every point. 4 bytes per neighbour (distances are recomputed from the points).
#pragma once

#include <cstdint>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

class NeighborTable {
 public:
  // k in [1, 256]. Keeps a reference to the tree's points, which must outlive the table.
  static StatusOr<NeighborTable> Build(const KdTree& tree, std::size_t k, Progress& progress = NullProgress());

  std::size_t k() const { return k_; }
  std::size_t size() const { return k_ == 0 ? 0 : index_.size() / k_; }
  // The nearest min(k, this->k()) neighbours of point i with their squared distances, nearest
  // first (fewer when the set is smaller), into `out`.
  void Get(std::size_t i, std::size_t k, std::vector<Neighbor>& out) const;

 private:
  NeighborTable(const std::vector<Eigen::Vector3f>& points, std::size_t k) : points_(&points), k_(k) {}
  const std::vector<Eigen::Vector3f>* points_;
  std::size_t k_;
  std::vector<std::uint32_t> index_;  // size() x k, UINT32_MAX past the last neighbour
};

}  // namespace symscan
