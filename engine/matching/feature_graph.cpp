#include "engine/matching/feature_graph.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>

#include <tbb/parallel_for.h>

#include "engine/core/union_find.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

Status FeatureGraphOptions::Validate() const {
  if (k_neighbors < 2 || k_neighbors > 1000) return InvalidArgumentError("FeatureGraphOptions.k_neighbors must be in [2, 1000]");
  if (!(distance_tolerance > 0)) return InvalidArgumentError("FeatureGraphOptions.distance_tolerance must be > 0");
  if (!(angle_tolerance_deg > 0 && angle_tolerance_deg < 90)) return InvalidArgumentError("FeatureGraphOptions.angle_tolerance_deg must be in (0, 90)");
  if (!(curvature_tolerance > 0)) return InvalidArgumentError("FeatureGraphOptions.curvature_tolerance must be > 0");
  if (!(max_cluster_gap >= 0)) return InvalidArgumentError("FeatureGraphOptions.max_cluster_gap must be >= 0");
  if (own_arc_links < 1 || own_arc_links > 10) return InvalidArgumentError("FeatureGraphOptions.own_arc_links must be in [1, 10]");
  if (!(straight_model_curvature >= 0)) return InvalidArgumentError("FeatureGraphOptions.straight_model_curvature must be >= 0");
  return Status::Ok();
}

namespace {

// Distance of x from the arc/line model of sample a.
double DistanceToModel(const LineSample& a, const Eigen::Vector3f& x, bool straight) {
  if (straight || a.line_curvature <= 0 || a.axis.squaredNorm() == 0) {
    const Eigen::Vector3f d = x - a.position;
    return (d - a.tangent * a.tangent.dot(d)).norm();
  }
  const Eigen::Vector3f r0 = a.position - a.axis_point;
  const float h0 = a.axis.dot(r0);
  const float radius = (r0 - h0 * a.axis).norm();
  const Eigen::Vector3f r = x - a.axis_point;
  const float h = a.axis.dot(r);
  const float radial = (r - h * a.axis).norm();
  return std::hypot(static_cast<double>(h - h0), static_cast<double>(radial - radius));
}


}  // namespace

bool OnSameArc(const LineSample& a, const LineSample& b, const FeatureGraphOptions& o) {
  const double cos_tol = std::cos(o.angle_tolerance_deg * M_PI / 180.0);
  if (std::fabs(a.tangent.dot(b.tangent)) < cos_tol) return false;
  if (a.normal.dot(b.normal) < cos_tol) return false;
  const bool straight = std::max(a.line_curvature, b.line_curvature) < o.straight_model_curvature;
  if (!straight && std::fabs(a.line_curvature - b.line_curvature) > o.curvature_tolerance) return false;
  // Along a gently curved run the chord to b deviates from a's tangent by d^2 kappa / 2.
  double tol = o.distance_tolerance;
  if (straight) {
    const double d = (b.position - a.position).norm();
    tol += 0.5 * d * d * std::max(a.line_curvature, b.line_curvature);
  }
  return DistanceToModel(a, b.position, straight) <= tol && DistanceToModel(b, a.position, straight) <= tol;
}

StatusOr<FeatureGraph> BuildFeatureGraph(const std::vector<LineSample>& samples, const FeatureGraphOptions& options,
                                         Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  const std::size_t n = samples.size();
  FeatureGraph g;
  g.cluster_of.assign(n, 0);
  if (n == 0) return g;
  std::vector<Eigen::Vector3f> pos(n);
  for (std::size_t i = 0; i < n; ++i) pos[i] = samples[i].position;
  KdTree tree(pos);
  std::vector<std::vector<std::uint32_t>> adj(n);
  std::atomic<bool> stopped{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 64), [&](const tbb::blocked_range<std::size_t>& r) {
    if (stopped) return;
    std::vector<Neighbor> nb;
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      tree.Knn(pos[i], static_cast<std::size_t>(options.k_neighbors) + 1, nb);
      int own_side[2] = {0, 0};
      std::vector<std::uint32_t>& out = adj[i];
      for (const auto& [j, d2] : nb) {
        if (j == i) continue;
        if (OnSameArc(samples[i], samples[j], options)) {
          const int side = samples[i].tangent.dot(pos[j] - pos[i]) >= 0 ? 1 : 0;
          if (own_side[side] >= options.own_arc_links) continue;
          ++own_side[side];
          out.push_back(j);
          continue;
        }
        bool arc_taken = false;
        for (std::uint32_t c : out) {
          if (!OnSameArc(samples[i], samples[c], options) && OnSameArc(samples[c], samples[j], options)) {
            arc_taken = true;
            break;
          }
        }
        if (!arc_taken) out.push_back(j);
      }
    }
    if (progress.was_interrupted()) stopped = true;
  });
  if (stopped) return CancelledError("BuildFeatureGraph: cancelled");
  UnionFind uf(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    for (std::uint32_t j : adj[i]) {
      g.edges.emplace_back(std::min(i, j), std::max(i, j));
      const bool close = options.max_cluster_gap <= 0 ||
                         (samples[i].position - samples[j].position).norm() <= options.max_cluster_gap;
      if (close && OnSameArc(samples[i], samples[j], options)) uf.Join(i, j);
    }
  }
  std::sort(g.edges.begin(), g.edges.end());
  g.edges.erase(std::unique(g.edges.begin(), g.edges.end()), g.edges.end());
  // Clusters numbered by their smallest member, so numbering is independent of threads.
  std::vector<std::int64_t> root_to_cluster(n, -1);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t root = uf.Find(i);
    if (root_to_cluster[root] < 0) {
      root_to_cluster[root] = static_cast<std::int64_t>(g.clusters.size());
      g.clusters.emplace_back();
    }
    const auto c = static_cast<std::uint32_t>(root_to_cluster[root]);
    g.cluster_of[i] = c;
    g.clusters[c].members.push_back(i);
  }
  for (LineCluster& c : g.clusters) {
    Eigen::Vector3f t0 = samples[c.members.front()].tangent, tsum = Eigen::Vector3f::Zero();
    for (std::uint32_t m : c.members) {
      const LineSample& s = samples[m];
      c.centroid += s.position;
      tsum += (s.tangent.dot(t0) < 0 ? -1.0f : 1.0f) * s.tangent;
      c.line_curvature += s.line_curvature;
      c.surface_curvature += s.surface_curvature;
    }
    const float k = static_cast<float>(c.members.size());
    c.centroid /= k;
    c.tangent = tsum.normalized();
    c.line_curvature /= k;
    c.surface_curvature /= k;
  }
  return g;
}

}  // namespace symscan
