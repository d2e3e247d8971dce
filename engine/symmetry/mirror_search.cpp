#include "engine/symmetry/mirror_search.h"

#include <algorithm>
#include <random>

namespace symscan {

Status MirrorSearchOptions::Validate() const {
  if (rounds < 0) return InvalidArgumentError("MirrorSearchOptions.rounds must be >= 0");
  if (candidates < 1) return InvalidArgumentError("MirrorSearchOptions.candidates must be >= 1");
  if (mirrors_per_seed < 0) return InvalidArgumentError("MirrorSearchOptions.mirrors_per_seed must be >= 0");
  if (!(min_support >= 0 && min_support <= 1)) return InvalidArgumentError("MirrorSearchOptions.min_support must be in [0, 1]");
  if (!(merge_fraction >= 0 && merge_fraction < 1)) return InvalidArgumentError("MirrorSearchOptions.merge_fraction must be in [0, 1)");
  if (!(merge_min_contact >= 0 && merge_min_contact <= 1)) return InvalidArgumentError("MirrorSearchOptions.merge_min_contact must be in [0, 1]");
  return Status::Ok();
}

std::vector<RigidTransform> VerifiedMirrors(const std::vector<std::pair<RigidTransform, double>>& relations,
                                            const MirrorSearchOptions& options) {
  std::vector<RigidTransform> out;
  for (const auto& [t, support] : relations)
    if (t.is_reflection() && support >= options.min_support) out.push_back(t);
  return out;
}

StatusOr<std::vector<SeededTransforms>> MirrorCandidates(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                                         const LineFeatures& features, const std::vector<RigidTransform>& mirrors,
                                                         const ValidationOptions& validation, const MirrorSearchOptions& options,
                                                         std::uint64_t seed) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!claimed.empty() && claimed.size() != index.cloud.size())
    return InvalidArgumentError("MirrorCandidates: claimed must have one entry per point");
  const double tolerance = validation.voxel_size_res * features.epsilon_res;
  auto is_free = [&](std::uint32_t j) { return claimed.empty() || claimed[j] < 0; };
  std::vector<SeededTransforms> jobs;
  if (mirrors.empty() || index.cloud.size() == 0) return jobs;
  std::vector<std::uint32_t> order(features.lines.size());
  for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<Neighbor> nb;
  for (std::uint32_t l : order) {
    if (jobs.size() >= static_cast<std::size_t>(options.candidates)) break;
    const Eigen::Vector3f p = features.lines[l].position;
    index.tree.Knn(p, 1, nb);
    if (nb.empty() || !is_free(nb[0].first)) continue;
    // The mirrors that move the seed by more than two voxels, nearest planes first (a seed moves
    // by twice its distance to the plane; ties keep the given order).
    std::vector<std::pair<double, std::size_t>> near;
    for (std::size_t k = 0; k < mirrors.size(); ++k) {
      const double moved = (mirrors[k].Apply(p.cast<double>()) - p.cast<double>()).norm();
      if (moved >= 2 * tolerance) near.emplace_back(moved, k);
    }
    std::stable_sort(near.begin(), near.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::size_t used = 0;
    for (const auto& [moved, k] : near) {
      if (options.mirrors_per_seed > 0 && used >= static_cast<std::size_t>(options.mirrors_per_seed)) break;
      if (jobs.size() >= static_cast<std::size_t>(options.candidates)) break;
      const Eigen::Vector3d q = mirrors[k].Apply(p.cast<double>());
      index.tree.Knn(q.cast<float>(), 1, nb);
      if (nb.empty() || !is_free(nb[0].first) || nb[0].second > tolerance * tolerance) continue;
      jobs.push_back({p.cast<double>(), {mirrors[k]}});
      ++used;
    }
  }
  return jobs;
}

StatusOr<SearchFind> FindMirrorCandidate(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                         const LineFeatures& features, const std::vector<RigidTransform>& mirrors,
                                         const ValidationOptions& validation, const MirrorSearchOptions& options,
                                         std::uint64_t seed, Progress& progress) {
  SYMSCAN_ASSIGN_OR_RETURN(const std::vector<SeededTransforms> jobs,
                           MirrorCandidates(index, claimed, features, mirrors, validation, options, seed));
  SearchFind found;
  if (jobs.empty()) return found;
  // Two instances: dropping weak ones never applies (ValidateDroppingWeakInstances keeps the
  // last one).
  SYMSCAN_ASSIGN_OR_RETURN(SeededValidation seeded, ValidateBestSeeded(index, claimed, jobs, features.epsilon_res, validation, 0.0,
                                                                       progress, options.keep_disjoint));
  if (seeded.best && options.keep_disjoint) found.disjoint = DisjointRunnersUp(seeded.best->validated, seeded.runners_up, jobs);
  found.best = std::move(seeded.best);
  return found;
}

}  // namespace symscan
