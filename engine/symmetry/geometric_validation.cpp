#include "engine/symmetry/geometric_validation.h"

#include <algorithm>
#include <cmath>

#include "engine/preprocess/poisson_disc_subsample.h"
#include "engine/symmetry/symmetry_grower.h"

namespace symscan {

Status ValidationOptions::Validate() const {
  if (!(voxel_size_res > 0)) return InvalidArgumentError("ValidationOptions.voxel_size_res must be > 0");
  if (!(comparison_radius_cells > 0)) return InvalidArgumentError("ValidationOptions.comparison_radius_cells must be > 0");
  if (!(max_normal_angle_deg > 0 && max_normal_angle_deg <= 90)) return InvalidArgumentError("ValidationOptions.max_normal_angle_deg must be in (0, 90]");
  if (!(max_offset_res > 0)) return InvalidArgumentError("ValidationOptions.max_offset_res must be > 0");
  if (reference_candidates < 1) return InvalidArgumentError("ValidationOptions.reference_candidates must be >= 1");
  if (!(offset_spread >= 0) || !std::isfinite(offset_spread)) return InvalidArgumentError("ValidationOptions.offset_spread must be >= 0");
  if (!(max_outlier_fraction >= 0 && max_outlier_fraction < 1)) return InvalidArgumentError("ValidationOptions.max_outlier_fraction must be in [0, 1)");
  if (!(max_hole_fraction >= 0 && max_hole_fraction < 1)) return InvalidArgumentError("ValidationOptions.max_hole_fraction must be in [0, 1)");
  if (min_points < 3) return InvalidArgumentError("ValidationOptions.min_points must be >= 3");
  if (max_voxels < 1) return InvalidArgumentError("ValidationOptions.max_voxels must be >= 1");
  if (max_flat_bridge < 0) return InvalidArgumentError("ValidationOptions.max_flat_bridge must be >= 0");
  if (!(flat_variation > 0 && flat_variation < 1.0 / 3.0)) return InvalidArgumentError("ValidationOptions.flat_variation must be in (0, 1/3)");
  if (!(flat_radius_comp > 0 && flat_radius_comp <= 1)) return InvalidArgumentError("ValidationOptions.flat_radius_comp must be in (0, 1]");
  if (!(flat_noise_factor >= 0)) return InvalidArgumentError("ValidationOptions.flat_noise_factor must be >= 0");
  if (!(noise >= 0) || !std::isfinite(noise)) return InvalidArgumentError("ValidationOptions.noise must be >= 0");
  if (!(fill_max_ratio >= 0) || !std::isfinite(fill_max_ratio)) return InvalidArgumentError("ValidationOptions.fill_max_ratio must be >= 0");
  if (!(fit_spacing_res >= 0) || !std::isfinite(fit_spacing_res)) return InvalidArgumentError("ValidationOptions.fit_spacing_res must be >= 0");
  if (!(fit_fraction > 0 && fit_fraction <= 1)) return InvalidArgumentError("ValidationOptions.fit_fraction must be in (0, 1]");
  if (!(seed_screen_fraction > 0 && seed_screen_fraction <= 1)) return InvalidArgumentError("ValidationOptions.seed_screen_fraction must be in (0, 1]");
  if (!(score_exponent >= 1 && score_exponent <= 2)) return InvalidArgumentError("ValidationOptions.score_exponent must be in [1, 2]");
  if (!(min_feature_support >= 0 && min_feature_support <= 1)) return InvalidArgumentError("ValidationOptions.min_feature_support must be in [0, 1]");
  if (!(min_feature_constraint >= 0 && min_feature_constraint < 1)) return InvalidArgumentError("ValidationOptions.min_feature_constraint must be in [0, 1)");
  return Status::Ok();
}

namespace {

// The scan indices of `from` that `keep` accepts, their positions and a k-d tree of them (wide
// leaves: the trees serve validation's radius queries).
template <class Indices, class Keep>
void BuildSubsetTree(const PointCloud& cloud, const Indices& from, Keep keep, std::vector<std::uint32_t>& points,
                     std::vector<Eigen::Vector3f>& positions, std::unique_ptr<KdTree>& tree) {
  tree.reset();  // it references `positions`
  points.clear();
  positions.clear();
  for (std::uint32_t j : from) {
    if (!keep(j)) continue;
    points.push_back(j);
    positions.push_back(cloud.positions[j]);
  }
  tree = std::make_unique<KdTree>(positions, KdTree::kWideLeafSize);
}

// 0, 1, ..., n - 1 as a range of scan indices.
struct AllIndices {
  std::uint32_t n;
  struct It {
    std::uint32_t j;
    std::uint32_t operator*() const { return j; }
    It& operator++() { return ++j, *this; }
    bool operator!=(const It& o) const { return j != o.j; }
  };
  It begin() const { return {0}; }
  It end() const { return {n}; }
};

}  // namespace

StatusOr<std::unique_ptr<ValidationIndex>> BuildValidationIndex(const PointCloud& cloud, const KdTree& tree,
                                                                const ValidationOptions& o, double epsilon_res,
                                                                std::uint64_t seed) {
  SYMSCAN_RETURN_IF_ERROR(o.Validate());
  if (!(epsilon_res > 0)) return InvalidArgumentError("BuildValidationIndex: epsilon_res must be > 0");
  auto index = std::unique_ptr<ValidationIndex>(new ValidationIndex(cloud, tree));
  if (cloud.empty()) return index;
  if (o.fit_spacing_res > 0) {
    SYMSCAN_ASSIGN_OR_RETURN(index->fit_points,
                             PoissonDiscSubsample(cloud.positions, {.radius = o.fit_spacing_res * epsilon_res, .seed = seed}));
  } else {
    if (o.fit_fraction >= 1) return index;
    // A hash of (seed, index) decides membership: the same subset for any thread count.
    const auto threshold = static_cast<std::uint64_t>(o.fit_fraction * 18446744073709551615.0);
    for (std::uint32_t j = 0; j < cloud.size(); ++j) {
      std::uint64_t h = (seed + 0x9E3779B97F4A7C15ull) ^ (static_cast<std::uint64_t>(j) * 0xBF58476D1CE4E5B9ull);
      h ^= h >> 31;
      h *= 0x94D049BB133111EBull;
      h ^= h >> 29;
      if (h <= threshold) index->fit_points.push_back(j);
    }
  }
  const std::vector<std::uint32_t> subset = std::move(index->fit_points);
  BuildSubsetTree(cloud, subset, [](std::uint32_t) { return true; }, index->fit_points, index->fit_positions,
                  index->fit_tree);
  return index;
}

StatusOr<bool> RefreshFreePoints(ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                 double rebuild_fraction) {
  if (!(rebuild_fraction > 0 && rebuild_fraction <= 1))
    return InvalidArgumentError("RefreshFreePoints: rebuild_fraction must be in (0, 1]");
  if (claimed.size() != index.cloud.size())
    return InvalidArgumentError("RefreshFreePoints: claimed must have one entry per point");
  if (index.free_tree && index.free_source != claimed.data())
    return InvalidArgumentError("RefreshFreePoints: the free points were taken from another claimed vector");
  const std::size_t held = index.free_tree ? index.free_points.size() : claimed.size();
  const auto now_claimed = static_cast<std::size_t>(
      std::count_if(claimed.begin(), claimed.end(), [](std::int32_t c) { return c >= 0; }));
  // Claims only grow: the points the tree left out are all still claimed.
  const std::size_t claimed_in_tree = now_claimed - (claimed.size() - held);
  if (static_cast<double>(claimed_in_tree) <= rebuild_fraction * static_cast<double>(held)) return false;
  auto is_free = [&](std::uint32_t j) { return claimed[j] < 0; };
  BuildSubsetTree(index.cloud, AllIndices{static_cast<std::uint32_t>(claimed.size())}, is_free, index.free_points,
                  index.free_positions, index.free_tree);
  index.free_source = claimed.data();
  if (index.fit_tree)
    BuildSubsetTree(index.cloud, index.fit_points, is_free, index.free_fit_points, index.free_fit_positions,
                    index.free_fit_tree);
  return true;
}

StatusOr<ValidatedSymmetry> ValidateSymmetry(const PointCloud& cloud, const KdTree& tree,
                                             const std::vector<std::int32_t>& claimed,
                                             const Eigen::Vector3d& reference,
                                             const std::vector<RigidTransform>& transforms, double epsilon_res,
                                             const ValidationOptions& o, Progress& progress) {
  const ValidationIndex index(cloud, tree);
  return ValidateSymmetry(index, claimed, reference, transforms, epsilon_res, o, progress);
}

StatusOr<ValidatedSymmetry> ValidateSymmetry(const ValidationIndex& index,
                                             const std::vector<std::int32_t>& claimed,
                                             const Eigen::Vector3d& reference,
                                             const std::vector<RigidTransform>& transforms, double epsilon_res,
                                             const ValidationOptions& o, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(o.Validate());
  if (!(epsilon_res > 0)) return InvalidArgumentError("ValidateSymmetry: epsilon_res must be > 0");
  if (!claimed.empty() && claimed.size() != index.cloud.size())
    return InvalidArgumentError("ValidateSymmetry: claimed must have one entry per point");
  if (transforms.empty()) return InvalidArgumentError("ValidateSymmetry: needs at least one transform besides the identity");
  if (!reference.allFinite()) return InvalidArgumentError("ValidateSymmetry: reference point is not finite");
  SymmetryGrower grower(index, claimed, reference, transforms, epsilon_res, o, progress);
  if (auto kept = grower.ScreenSeed()) {
    ValidationOptions unscreened = o;
    unscreened.seed_screen_fraction = 1;
    return ValidateSymmetry(index, claimed, reference, *kept, epsilon_res, unscreened, progress);
  }
  SYMSCAN_RETURN_IF_ERROR(grower.Grow());
  SYMSCAN_RETURN_IF_ERROR(grower.FillEnclosedRegions());
  return grower.Finish();
}

double SymmetryScore(std::size_t urshape_voxels, std::size_t instances, const ValidationOptions& options) {
  return static_cast<double>(urshape_voxels) * std::pow(static_cast<double>(instances), options.score_exponent);
}

std::size_t CoveredPoints(const ValidatedSymmetry& v) {
  std::size_t n = 0;
  for (auto c : v.instance_points) n += c;
  return n;
}

}  // namespace symscan
