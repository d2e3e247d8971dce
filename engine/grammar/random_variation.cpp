#include "engine/grammar/random_variation.h"

#include <algorithm>
#include <numeric>
#include <random>
#include <set>
#include <tuple>
#include <utility>

namespace symscan {

Status VariationOptions::Validate() const {
  if (max_operations < 1) return InvalidArgumentError("VariationOptions.max_operations must be >= 1");
  if (max_failures < 1) return InvalidArgumentError("VariationOptions.max_failures must be >= 1");
  return Status::Ok();
}

StatusOr<Variation> RandomVariation(const TriangleMesh& mesh, const MeshVoxelGeometry& geometry,
                                    const ShapeGrammar& grammar, const VariationOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  Variation out;
  if (grammar.sites.empty()) {
    out.mesh = mesh;
    return out;
  }
  for (const GrammarDockingSite& site : grammar.sites)
    if (site.transformation < 0 || site.transformation >= static_cast<int>(grammar.transformations.size()))
      return InvalidArgumentError("RandomVariation: docking site " + std::to_string(site.id) + " names transformation " +
                                  std::to_string(site.transformation) + " of " +
                                  std::to_string(grammar.transformations.size()));
  // A random order of the sites: each is drawn at most once per variant.
  std::vector<std::size_t> order(grammar.sites.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::mt19937_64 rng(options.seed * 0x9E3779B97F4A7C15ull + 0x5851F42D4C957F2Dull);
  std::shuffle(order.begin(), order.end(), rng);
  using Ijk = std::tuple<int, int, int>;
  std::set<Ijk> used;
  std::vector<SiteOperation> kept;
  int failures = 0;
  for (std::size_t k = 0; k < order.size() && kept.size() < options.max_operations && failures < options.max_failures; ++k) {
    if (progress.was_interrupted()) return CancelledError("RandomVariation: cancelled");
    const GrammarDockingSite& site = grammar.sites[order[k]];
    const SiteOperation op{&site, grammar.transformations[static_cast<std::size_t>(site.transformation)]};
    std::vector<Ijk> footprint;
    bool independent = true;
    for (const Eigen::Vector3i& v : OperationFootprint(geometry, op)) {
      footprint.emplace_back(v.x(), v.y(), v.z());
      if (used.count(footprint.back())) independent = false;
    }
    if (!independent) {
      ++failures;
      ++out.failed_draws;
      continue;
    }
    failures = 0;
    used.insert(footprint.begin(), footprint.end());
    kept.push_back(op);
    out.sites.push_back(site.id);
  }
  SYMSCAN_ASSIGN_OR_RETURN(out.mesh, ApplyShapeOperations(mesh, geometry, kept, progress));
  return out;
}

}  // namespace symscan
