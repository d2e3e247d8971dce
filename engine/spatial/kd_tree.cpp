#include "engine/spatial/kd_tree.h"

#include <algorithm>

#include <nanoflann.hpp>

namespace symscan {
namespace {

struct Adaptor {
  const std::vector<Eigen::Vector3f>& pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i][static_cast<int>(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};

// nanoflann's KNNResultSet with the worst distance starting at r^2 (nanoflann's starts at the
// largest float): the search only adds, and only descends towards, points closer than r.
class BoundedKnnResultSet {
 public:
  using DistanceType = float;
  using IndexType = std::uint32_t;
  BoundedKnnResultSet(std::size_t capacity, float r2, std::uint32_t* idx, float* d2)
      : idx_(idx), d2_(d2), capacity_(capacity) {
    d2_[capacity_ - 1] = r2;
  }
  std::size_t size() const { return count_; }
  bool full() const { return count_ == capacity_; }
  bool addPoint(float dist, std::uint32_t index) {
    std::size_t i = count_;
    for (; i > 0 && d2_[i - 1] > dist; --i) {
      if (i < capacity_) d2_[i] = d2_[i - 1], idx_[i] = idx_[i - 1];
    }
    if (i < capacity_) d2_[i] = dist, idx_[i] = index;
    if (count_ < capacity_) ++count_;
    return true;
  }
  float worstDist() const { return d2_[capacity_ - 1]; }

 private:
  std::uint32_t* idx_;
  float* d2_;
  std::size_t capacity_, count_ = 0;
};

// Counts the accepted points closer than r, stopping the search at `limit`.
class CountingResultSet {
 public:
  using DistanceType = float;
  using IndexType = std::uint32_t;
  CountingResultSet(float r2, std::size_t limit, const std::function<bool(std::uint32_t)>& accept)
      : r2_(r2), limit_(limit), accept_(accept) {}
  std::size_t size() const { return count_; }
  bool full() const { return true; }
  bool addPoint(float dist, std::uint32_t index) {
    if (dist < r2_ && accept_(index)) ++count_;
    return count_ < limit_;
  }
  float worstDist() const { return r2_; }

 private:
  float r2_;
  std::size_t limit_, count_ = 0;
  const std::function<bool(std::uint32_t)>& accept_;
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>, Adaptor, 3, std::uint32_t>;

}  // namespace

struct KdTree::Impl {
  Impl(const std::vector<Eigen::Vector3f>& p, std::size_t leaf_size)
      : adaptor{p}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(leaf_size)) {
    tree.buildIndex();
  }
  Adaptor adaptor;
  Tree tree;
};

KdTree::KdTree(const std::vector<Eigen::Vector3f>& points, std::size_t leaf_size)
    : points_(points), impl_(std::make_unique<Impl>(points, std::max<std::size_t>(1, leaf_size))) {}
KdTree::~KdTree() = default;

std::size_t KdTree::size() const { return points_.size(); }

void KdTree::Knn(const Eigen::Vector3f& q, std::size_t k, std::vector<Neighbor>& out, float max_radius) const {
  k = std::min(k, points_.size());
  out.resize(k);
  if (k == 0) return;
  thread_local std::vector<std::uint32_t> idx;
  thread_local std::vector<float> d2;
  idx.resize(k);
  d2.resize(k);
  // An infinite radius is the plain k nearest (every distance is below +inf).
  BoundedKnnResultSet rs(k, max_radius * max_radius, idx.data(), d2.data());
  impl_->tree.findNeighbors(rs, q.data(), nanoflann::SearchParams());
  const std::size_t found = rs.size();
  out.resize(found);
  for (std::size_t i = 0; i < found; ++i) out[i] = {idx[i], d2[i]};
}

void KdTree::Radius(const Eigen::Vector3f& q, float radius, std::vector<Neighbor>& out, bool sorted) const {
  out.clear();
  if (points_.empty()) return;
  nanoflann::SearchParams params(32, 0.0f, sorted);
  impl_->tree.radiusSearch(q.data(), radius * radius, out, params);
}

std::size_t KdTree::CountWithin(const Eigen::Vector3f& q, float radius, std::size_t limit,
                                const std::function<bool(std::uint32_t)>& accept) const {
  if (points_.empty() || limit == 0) return 0;
  CountingResultSet rs(radius * radius, limit, accept);
  impl_->tree.findNeighbors(rs, q.data(), nanoflann::SearchParams());
  return rs.size();
}

}  // namespace symscan
