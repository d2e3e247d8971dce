#include "engine/symmetry/refine_symmetry.h"

#include <algorithm>
#include <map>
#include <random>

#include <tbb/parallel_for.h>

namespace symscan {

Status RefinementOptions::Validate() const {
  if (sampled_bases < 0) return InvalidArgumentError("RefinementOptions.sampled_bases must be >= 0");
  if (prediction_rounds < 0) return InvalidArgumentError("RefinementOptions.prediction_rounds must be >= 0");
  if (max_instances < 2) return InvalidArgumentError("RefinementOptions.max_instances must be >= 2");
  if (!(same_map_feat > 0)) return InvalidArgumentError("RefinementOptions.same_map_feat must be > 0");
  if (!(min_instance_fraction >= 0 && min_instance_fraction < 1)) return InvalidArgumentError("RefinementOptions.min_instance_fraction must be in [0, 1)");
  return Status::Ok();
}

namespace {

// Instance owning the scan point nearest to `p`, or -1.
int InstanceAt(const KdTree& tree, const PointLabels& point_instance, const Eigen::Vector3d& p,
               double radius) {
  std::vector<Neighbor> nb;
  tree.Knn(p.cast<float>(), 1, nb);
  if (nb.empty() || nb[0].second > radius * radius) return -1;
  return point_instance[nb[0].first];
}

// Whether the scan point nearest to `p` (within `radius`) belongs to an earlier symmetry.
bool OnClaimed(const KdTree& tree, const std::vector<std::int32_t>& claimed, const Eigen::Vector3d& p, double radius) {
  if (claimed.empty()) return false;
  std::vector<Neighbor> nb;
  tree.Knn(p.cast<float>(), 1, nb);
  return !nb.empty() && nb[0].second <= radius * radius && claimed[nb[0].first] >= 0;
}

}  // namespace

std::vector<std::size_t> NearestInstances(const std::vector<RigidTransform>& instances, const Eigen::Vector3d& reference) {
  std::vector<Eigen::Vector3d> at;
  at.reserve(instances.size());
  for (const auto& t : instances) at.push_back(t.Apply(reference));
  std::vector<std::size_t> nearest(instances.size());
  for (std::size_t i = 0; i < at.size(); ++i) {
    nearest[i] = i;
    double d_best = 1e300;
    for (std::size_t j = 0; j < at.size(); ++j) {
      const double d = (at[j] - at[i]).norm();
      if (j != i && d < d_best) d_best = d, nearest[i] = j;
    }
  }
  return nearest;
}

std::vector<std::size_t> AdditionsToValidate(const std::vector<double>& scores, std::size_t instances,
                                             std::size_t per_instance) {
  std::vector<std::size_t> order(scores.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const std::size_t cap = per_instance * std::max<std::size_t>(1, instances);
  if (per_instance == 0 || scores.size() <= cap) return order;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return scores[a] > scores[b]; });
  order.resize(cap);
  std::sort(order.begin(), order.end());
  return order;
}

bool KeepsExtension(const ValidatedSymmetry& current, const ValidatedSymmetry& extended) {
  return extended.score > current.score && CoveredPoints(extended) >= CoveredPoints(current);
}

StatusOr<RefinementStats> RefineSymmetry(const ValidationIndex& index,
                                         const std::vector<std::int32_t>& claimed, const LineFeatures& features,
                                         const LineMatcher& matcher, const std::vector<char>& usable_bases,
                                         const InnerLoopOptions& inner, const ValidationOptions& validation,
                                         const RefinementOptions& options, std::uint64_t seed, SymmetryCandidate& symmetry,
                                         Progress& progress, const std::vector<RigidTransform>& lattice_steps) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  RefinementStats stats;
  std::vector<RigidTransform> transforms(symmetry.validated.instances.begin() + 1, symmetry.validated.instances.end());
  const std::size_t known = transforms.size();
  std::vector<double> added_score;  // line score of each transform added (transforms[known + i])
  const double same_place = validation.voxel_size_res * features.epsilon_res;
  const double near = options.same_map_feat * features.epsilon_feat;
  auto is_new = [&](const RigidTransform& t) {
    const Eigen::Vector3d target = t.Apply(symmetry.reference);
    if ((target - symmetry.reference).norm() < same_place) return false;
    for (const auto& e : transforms)
      if ((e.Apply(symmetry.reference) - target).norm() < same_place) return false;
    return true;
  };
  std::vector<std::uint32_t> usable;
  for (std::uint32_t i = 0; i < features.bases.size(); ++i)
    if (usable_bases.empty() || usable_bases[i]) usable.push_back(i);

  // 1. Votes for adjacent bases, clustered in the urshape on an eps_feat grid.
  struct Vote {
    int count = 0;
    std::uint32_t representative = UINT32_MAX;  // a base inside instance 0
  };
  std::map<std::tuple<int, int, int>, Vote> votes;
  const auto& inst = symmetry.validated.instances;
  for (std::uint32_t b : usable) {
    if (b == symmetry.lines.base0) continue;
    const Eigen::Vector3d c = features.bases[b].corner.cast<double>();
    const int i = InstanceAt(index.tree, symmetry.validated.point_instance, c, near);
    if (i < 0) continue;
    const Eigen::Vector3d u = inst[static_cast<std::size_t>(i)].Inverse().Apply(c) / features.epsilon_feat;
    Vote& v = votes[{static_cast<int>(std::floor(u.x())), static_cast<int>(std::floor(u.y())), static_cast<int>(std::floor(u.z()))}];
    ++v.count;
    if (i == 0 && v.representative == UINT32_MAX) v.representative = b;
  }
  std::vector<std::pair<int, std::uint32_t>> weighted;
  for (const auto& [key, v] : votes)
    if (v.representative != UINT32_MAX && v.count > 1) weighted.emplace_back(v.count, v.representative);
  std::mt19937_64 rng(seed ^ 0xA5A5A5A5ull);
  // The sampled bases do not depend on the matches: drawn first, matched in parallel, used in
  // the order drawn.
  std::vector<std::uint32_t> picked;
  for (int s = 0; s < options.sampled_bases && !weighted.empty(); ++s) {
    std::vector<double> w;
    for (const auto& [c, b] : weighted) w.push_back(c);
    const std::size_t pick = std::discrete_distribution<std::size_t>(w.begin(), w.end())(rng);
    picked.push_back(weighted[pick].second);
    weighted.erase(weighted.begin() + static_cast<std::ptrdiff_t>(pick));
  }
  std::vector<LineSymmetryCandidate> matched(picked.size());
  tbb::parallel_for(std::size_t{0}, picked.size(), [&](std::size_t k) {
    matched[k] = matcher.MatchAllCached(picked[k], usable, usable_bases);
  });
  for (std::size_t k = 0; k < picked.size(); ++k) {
    const std::uint32_t b = picked[k];
    const LineSymmetryCandidate& c = matched[k];
    for (const LineMatch& m : c.matches) {
      // m maps the neighbourhood of b (inside instance 0) onto a new place: an instance
      // transform of the urshape, unless it lands on a known instance.
      if (InstanceAt(index.tree, symmetry.validated.point_instance, m.transform.Apply(features.bases[b].corner.cast<double>()), near) >= 0) continue;
      if (transforms.size() + 1 >= options.max_instances || !is_new(m.transform)) continue;
      transforms.push_back(m.transform);
      added_score.push_back(m.score);
      ++stats.added_by_bases;
    }
    if (progress.was_interrupted()) return CancelledError("RefineSymmetry: cancelled");
  }

  // 2. Prediction: continue the pattern of neighbouring instances.
  for (int round = 0; round < options.prediction_rounds; ++round) {
    std::vector<RigidTransform> all = {RigidTransform()};
    all.insert(all.end(), transforms.begin(), transforms.end());
    // Proposals in a fixed order, scored in parallel (thousands of growths on a city block),
    // then kept in that order unless within a voxel of one kept before.
    struct Proposal {
      RigidTransform transform;
      bool lattice = false;
      bool ok = false;
      double score = 0;
    };
    std::vector<Proposal> proposals;
    const std::vector<std::size_t> nearest = NearestInstances(all, symmetry.reference);
    for (std::size_t i = 0; i < all.size(); ++i) {
      // The nearest other instance defines the step.
      const std::size_t j_best = nearest[i];
      if (j_best == i) continue;
      const RigidTransform step = all[j_best] * all[i].Inverse();
      const RigidTransform predicted = step * all[j_best];
      if (is_new(predicted)) proposals.push_back({predicted, false});
    }
    for (const RigidTransform& step : lattice_steps)
      for (const RigidTransform& t : all) {
        const RigidTransform predicted = step * t;
        if (is_new(predicted)) proposals.push_back({predicted, true});
      }
    tbb::parallel_for(std::size_t{0}, proposals.size(), [&](std::size_t p) {
      Proposal& x = proposals[p];
      if (x.lattice && OnClaimed(index.tree, claimed, x.transform.Apply(symmetry.reference), near)) return;
      x.score = matcher.Score(symmetry.lines.base0, x.transform);
      x.ok = x.score >= inner.min_match_score;
    });
    std::vector<RigidTransform> found;
    std::vector<double> found_score;
    std::size_t by_neighbours = 0;
    for (const Proposal& x : proposals) {
      if (!x.ok) continue;
      const Eigen::Vector3d at = x.transform.Apply(symmetry.reference);
      bool dup = false;
      for (const auto& f : found) dup = dup || (f.Apply(symmetry.reference) - at).norm() < same_place;
      if (dup) continue;
      found.push_back(x.transform);
      found_score.push_back(x.score);
      by_neighbours += x.lattice ? 0 : 1;
    }
    if (found.empty()) break;
    for (std::size_t f = 0; f < found.size(); ++f) {
      if (transforms.size() + 1 >= options.max_instances) break;
      transforms.push_back(found[f]);
      added_score.push_back(found_score[f]);
      ++(f < by_neighbours ? stats.added_by_prediction : stats.added_by_lattice);
    }
    if (progress.was_interrupted()) return CancelledError("RefineSymmetry: cancelled");
  }
  if (stats.added_by_bases + stats.added_by_prediction + stats.added_by_lattice == 0) return stats;
  // The validation below costs a plane fit per instance and voxel: of thousands of additions on
  // a city block (where other designs' windows match some of the urshape's lines), the best
  // scoring max_added_per_instance per instance known are validated, ties in order found.
  const std::vector<std::size_t> validated = AdditionsToValidate(added_score, known + 1, options.max_added_per_instance);
  if (validated.size() < added_score.size()) {
    std::vector<RigidTransform> kept(transforms.begin(), transforms.begin() + static_cast<std::ptrdiff_t>(known));
    for (std::size_t i : validated) kept.push_back(transforms[known + i]);
    stats.not_validated = added_score.size() - validated.size();
    transforms = std::move(kept);
  }
  SYMSCAN_ASSIGN_OR_RETURN(auto revalidated, ValidateDroppingWeakInstances(index, claimed, symmetry.reference, transforms,
                                                                           features.epsilon_res, validation,
                                                                           options.min_instance_fraction, progress));
  if (KeepsExtension(symmetry.validated, revalidated)) symmetry.validated = std::move(revalidated);
  return stats;
}

}  // namespace symscan
