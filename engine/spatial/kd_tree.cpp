#include "engine/spatial/kd_tree.h"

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

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>, Adaptor, 3, std::uint32_t>;

}  // namespace

struct KdTree::Impl {
  explicit Impl(const std::vector<Eigen::Vector3f>& p) : adaptor{p}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    tree.buildIndex();
  }
  Adaptor adaptor;
  Tree tree;
};

KdTree::KdTree(const std::vector<Eigen::Vector3f>& points) : points_(points), impl_(std::make_unique<Impl>(points)) {}
KdTree::~KdTree() = default;

std::size_t KdTree::size() const { return points_.size(); }

void KdTree::Knn(const Eigen::Vector3f& q, std::size_t k, std::vector<Neighbor>& out) const {
  k = std::min(k, points_.size());
  out.resize(k);
  if (k == 0) return;
  thread_local std::vector<std::uint32_t> idx;
  thread_local std::vector<float> d2;
  idx.resize(k);
  d2.resize(k);
  nanoflann::KNNResultSet<float, std::uint32_t> rs(k);
  rs.init(idx.data(), d2.data());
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

}  // namespace symscan
