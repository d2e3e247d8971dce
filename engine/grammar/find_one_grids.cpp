#include "engine/grammar/find_one_grids.h"

#include <cmath>
#include <string>

namespace symscan {

Status OneGridOptions::Validate() const {
  if (!(feature_fraction > 0 && feature_fraction <= 1))
    return InvalidArgumentError("OneGridOptions.feature_fraction must be in (0, 1], got " +
                                std::to_string(feature_fraction));
  SYMSCAN_RETURN_IF_ERROR(CheckRange("OneGridOptions.max_count", max_count, 2, 1000000));
  return Status::Ok();
}

namespace {

// The element's voxels with a feature line T does not slide along itself.
std::vector<std::uint32_t> InformativeFeatures(const RSymmetrySolver& solver, const RigidTransform& T,
                                               const std::vector<std::uint32_t>& element) {
  const MeshVoxelGeometry& g = solver.geometry();
  const double radius = solver.options().comparison_radius_voxels * g.voxel_size();
  const bool translation = T.RotationAngleTo(RigidTransform()) < 1e-9 && !T.is_reflection();
  const Eigen::Vector3d along = T.translation().normalized();
  const double cos_tol = std::cos(std::max(g.angle_tolerance_rad(), 1e-3));
  std::vector<std::uint32_t> out;
  for (std::uint32_t i : element) {
    const LocalGeometry local = g.Around(g.Center(i), radius);
    for (const LocalLine& line : local.lines)
      if (!translation || std::fabs(line.direction.dot(along)) < cos_tol) {
        out.push_back(i);
        break;
      }
  }
  return out;
}

}  // namespace

StatusOr<std::vector<GrammarGrid>> FindOneGrids(const RSymmetrySolver& solver,
                                                const std::vector<RigidTransform>& transformations,
                                                const std::vector<const RSymmetry*>& forward,
                                                const std::vector<TransformationOperations>& operations,
                                                const OneGridOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  std::vector<GrammarGrid> grids;
  std::vector<char> taken(transformations.size(), 0);
  for (const TransformationOperations& ops : operations) {
    if (ops.insert_sites.empty() || ops.delete_sites.empty() || taken[ops.transformation]) continue;
    taken[ops.transformation] = 1;
    if (ops.inverse >= 0) taken[ops.inverse] = 1;
    const RigidTransform& T = transformations[ops.transformation];
    const RSymmetry& sym = *forward[ops.transformation];
    // The first copy: the delete's secondary docker where it is r-symmetric under T.
    std::vector<std::uint32_t> element;
    for (std::uint32_t i : ops.delete_secondary_dockers.front())
      if (sym.r_symmetric[i]) element.push_back(i);
    const std::vector<std::uint32_t> features = InformativeFeatures(solver, T, element);
    int count = 1;
    if (!features.empty()) {
      RigidTransform power = T;
      for (int k = 1; k < options.max_count; ++k) {
        if (progress.was_interrupted()) return CancelledError("FindOneGrids: cancelled");
        SYMSCAN_ASSIGN_OR_RETURN(const RSymmetry step, solver.Compute(power, progress));
        std::size_t kept = 0;
        for (std::uint32_t i : features) kept += step.symmetric[i];
        if (static_cast<double>(kept) < options.feature_fraction * static_cast<double>(features.size())) break;
        count = k + 1;
        power = T * power;
      }
    }
    GrammarGrid grid;
    grid.id = static_cast<int>(grids.size());
    grid.k = 1;
    grid.generators = {ops.transformation};
    grid.counts = {count};
    grid.insert_site = ops.insert_sites.front();
    grid.delete_site = ops.delete_sites.front();
    grids.push_back(std::move(grid));
  }
  return grids;
}

}  // namespace symscan
