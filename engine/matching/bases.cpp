#include "engine/matching/bases.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace symscan {

Status BaseOptions::Validate() const {
  if (min_cluster_segments < 1) return InvalidArgumentError("BaseOptions.min_cluster_segments must be >= 1");
  if (!(min_motion_angle_deg > 0 && min_motion_angle_deg <= 90)) return InvalidArgumentError("BaseOptions.min_motion_angle_deg must be in (0, 90]");
  if (max_pair_distance && !(*max_pair_distance > 0)) return InvalidArgumentError("BaseOptions.max_pair_distance must be > 0");
  if (far_pair_distance && !(*far_pair_distance > 0)) return InvalidArgumentError("BaseOptions.far_pair_distance must be > 0");
  if (far_partners < 0) return InvalidArgumentError("BaseOptions.far_partners must be >= 0");
  return Status::Ok();
}

namespace {

// The sample's slippable motion as a unit twist at `ref`, lengths scaled by 1/`length`.
Eigen::Matrix<double, 6, 1> Twist(const LineSample& s, const Eigen::Vector3d& ref, double length) {
  Eigen::Matrix<double, 6, 1> x;
  if (s.line_curvature > 0 && s.axis.squaredNorm() > 0) {
    const Eigen::Vector3d w = s.axis.cast<double>();
    x.head<3>() = w * length;  // rotation by 1 rad moves points at distance L by L: comparable
    x.tail<3>() = w.cross(ref - s.axis_point.cast<double>());
  } else {
    x.head<3>().setZero();
    x.tail<3>() = s.tangent.cast<double>();
  }
  return x.normalized();
}

}  // namespace

StatusOr<std::vector<Base>> ExtractBases(const std::vector<LineSample>& samples, const FeatureGraph& graph,
                                         const BaseOptions& options) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  const bool far = options.far_pair_distance && options.far_partners > 0 &&
                   (!options.max_pair_distance || *options.far_pair_distance > *options.max_pair_distance);
  const std::optional<double> limit = far ? options.far_pair_distance : options.max_pair_distance;
  // Closest connecting edge per unordered cluster pair.
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::pair<float, std::pair<std::uint32_t, std::uint32_t>>> best;
  for (const auto& [a, b] : graph.edges) {
    const std::uint32_t ca = graph.cluster_of[a], cb = graph.cluster_of[b];
    if (ca == cb) continue;
    if (graph.clusters[ca].members.size() < options.min_cluster_segments ||
        graph.clusters[cb].members.size() < options.min_cluster_segments) continue;
    const float d = (samples[a].position - samples[b].position).squaredNorm();
    if (limit && d > *limit * *limit) continue;
    const auto key = std::make_pair(std::min(ca, cb), std::max(ca, cb));
    const auto e = ca < cb ? std::make_pair(a, b) : std::make_pair(b, a);
    auto it = best.find(key);
    if (it == best.end() || d < it->second.first) best[key] = {d, e};
  }
  const double cos_min = std::cos(options.min_motion_angle_deg * M_PI / 180.0);
  auto union_slippable = [&](std::uint32_t ia, std::uint32_t ib) {
    const Eigen::Vector3d pa = samples[ia].position.cast<double>(), pb = samples[ib].position.cast<double>();
    const Eigen::Vector3d ref = 0.5 * (pa + pb);
    const double length = std::max((pa - pb).norm(), 1e-9);
    return std::fabs(Twist(samples[ia], ref, length).dot(Twist(samples[ib], ref, length))) > cos_min;
  };
  for (auto it = best.begin(); it != best.end();) {
    if (union_slippable(it->second.second.first, it->second.second.second)) it = best.erase(it);
    else ++it;
  }
  if (far) {
    // Pairs beyond max_pair_distance survive only as one of the nearest `far_partners` of a
    // cluster that lacks near partners.
    const double near2 = options.max_pair_distance ? *options.max_pair_distance * *options.max_pair_distance : 1e300;
    std::map<std::uint32_t, std::vector<std::pair<float, std::uint32_t>>> partners;  // cluster -> (d2, other)
    std::map<std::uint32_t, int> near_count;
    for (const auto& [key, val] : best) {
      partners[key.first].emplace_back(val.first, key.second);
      partners[key.second].emplace_back(val.first, key.first);
      if (val.first <= near2) ++near_count[key.first], ++near_count[key.second];
    }
    std::set<std::pair<std::uint32_t, std::uint32_t>> keep;
    for (auto& [c, list] : partners) {
      const int have = near_count[c];
      if (have >= options.far_partners) continue;
      std::sort(list.begin(), list.end());
      int added = 0;
      for (const auto& [d2, other] : list) {
        if (d2 <= near2) continue;
        if (have + added >= options.far_partners) break;
        keep.insert({std::min(c, other), std::max(c, other)});
        ++added;
      }
    }
    for (auto it = best.begin(); it != best.end();) {
      if (it->second.first > near2 && !keep.count(it->first)) it = best.erase(it);
      else ++it;
    }
  }
  std::vector<Base> bases;
  for (const auto& [key, val] : best) {
    const auto [ia, ib] = val.second;
    const LineSample& sa = samples[ia];
    const LineSample& sb = samples[ib];
    const Eigen::Vector3d pa = sa.position.cast<double>(), pb = sb.position.cast<double>();
    const Eigen::Vector3d ref = 0.5 * (pa + pb);
    const double length = std::max((pa - pb).norm(), 1e-9);
    // Implicit corner: closest points of the two tangent lines.
    const Eigen::Vector3d ta = sa.tangent.cast<double>(), tb = sb.tangent.cast<double>();
    const Eigen::Vector3d w0 = pa - pb;
    const double b = ta.dot(tb), d = ta.dot(w0), e = tb.dot(w0);
    const double den = 1.0 - b * b;
    Eigen::Vector3d corner = ref;
    if (den > 1e-6) {
      const double s = (b * e - d) / den, t = (e - b * d) / den;
      corner = 0.5 * ((pa + s * ta) + (pb + t * tb));
      // A corner far outside the pair (nearly parallel lines) is no better than the midpoint.
      if ((corner - ref).norm() > 4 * length) corner = ref;
    }
    const LineCluster& ca = graph.clusters[key.first];
    const LineCluster& cb = graph.clusters[key.second];
    auto axis_toward = [&](const Eigen::Vector3d& t, const Eigen::Vector3d& p, const LineCluster& c) {
      Eigen::Vector3d dir = c.centroid.cast<double>() - corner;
      if (dir.squaredNorm() < 1e-18) dir = p - corner;
      return t.dot(dir) >= 0 ? t : Eigen::Vector3d(-t);
    };
    BaseDescriptor desc;
    desc.curvature_a = sa.line_curvature;
    desc.curvature_b = sb.line_curvature;
    const float na = static_cast<float>(ca.members.size()), nb = static_cast<float>(cb.members.size());
    desc.surface_curvature = (ca.surface_curvature * na + cb.surface_curvature * nb) / (na + nb);
    desc.angle = static_cast<float>(std::acos(std::min(1.0, std::fabs(b))));
    desc.both_straight = sa.line_curvature == 0 && sb.line_curvature == 0;
    for (int order = 0; order < 2; ++order) {
      const bool swap = order == 1;
      const LineSample& s1 = swap ? sb : sa;
      const LineSample& s2 = swap ? sa : sb;
      const LineCluster& c1 = swap ? cb : ca;
      const LineCluster& c2 = swap ? ca : cb;
      Eigen::Vector3d e1 = axis_toward(s1.tangent.cast<double>(), s1.position.cast<double>(), c1);
      Eigen::Vector3d e2 = axis_toward(s2.tangent.cast<double>(), s2.position.cast<double>(), c2);
      e2 -= e1 * e1.dot(e2);
      if (e2.norm() < 1e-9) continue;
      e2.normalize();
      Base base;
      base.cluster_a = swap ? key.second : key.first;
      base.cluster_b = swap ? key.first : key.second;
      base.sample_a = swap ? ib : ia;
      base.sample_b = swap ? ia : ib;
      base.corner = corner.cast<float>();
      base.frame.col(0) = e1.cast<float>();
      base.frame.col(1) = e2.cast<float>();
      // Third axis on the surface's side (mean normal), not e1 x e2: frames are then left- or
      // right-handed, and a mirror symmetry maps a frame onto one of opposite handedness, so
      // AlignBases yields the reflection directly (thesis 4.2.2).
      Eigen::Vector3d e3 = e1.cross(e2);
      if (e3.dot((s1.normal + s2.normal).cast<double>()) < 0) e3 = -e3;
      base.frame.col(2) = e3.cast<float>();
      base.descriptor = desc;
      if (swap) std::swap(base.descriptor.curvature_a, base.descriptor.curvature_b);
      base.descriptor.normal_a = base.frame.transpose() * s1.normal;
      base.descriptor.normal_b = base.frame.transpose() * s2.normal;
      bases.push_back(base);
    }
  }
  return bases;
}

}  // namespace symscan
