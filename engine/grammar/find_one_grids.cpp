#include "engine/grammar/find_one_grids.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>

#include "engine/grammar/same_transformation.h"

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

namespace {

struct Found {
  GrammarGrid grid;
  std::vector<std::uint32_t> element;
};

double Overlap(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b) {
  std::vector<std::uint32_t> common;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common));
  const std::size_t both = a.size() + b.size() - common.size();
  return both == 0 ? 0 : static_cast<double>(common.size()) / static_cast<double>(both);
}

// Simpler generators first: proper motions, then small turns, then short moves.
// (Turns compared in micro-radian steps, so the order is a strict weak one.)
bool Simpler(const RigidTransform& a, const RigidTransform& b) {
  if (a.is_reflection() != b.is_reflection()) return !a.is_reflection();
  const long long ta = std::llround(a.RotationAngleTo(RigidTransform()) * 1e6);
  const long long tb = std::llround(b.RotationAngleTo(RigidTransform()) * 1e6);
  if (ta != tb) return ta < tb;
  return a.translation().norm() < b.translation().norm();
}

}  // namespace

StatusOr<std::vector<GrammarGrid>> FindOneGrids(const RSymmetrySolver& solver,
                                                const std::vector<RigidTransform>& transformations,
                                                const std::vector<const RSymmetry*>& forward,
                                                const std::vector<TransformationOperations>& operations,
                                                const OneGridOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  std::vector<Found> found;
  std::vector<char> taken(transformations.size(), 0);
  for (const TransformationOperations& ops : operations) {
    if (ops.insert_sites.empty() || ops.delete_sites.empty() || taken[ops.transformation]) continue;
    taken[ops.transformation] = 1;
    if (ops.inverse >= 0) taken[ops.inverse] = 1;
    const RigidTransform& T = transformations[ops.transformation];
    const RSymmetry& sym = *forward[ops.transformation];
    // The first copy: the delete's secondary docker where it is r-symmetric under T.
    Found f;
    for (std::uint32_t i : ops.delete_secondary_dockers.front())
      if (sym.r_symmetric[i]) f.element.push_back(i);
    const std::vector<std::uint32_t> features = InformativeFeatures(solver, T, f.element);
    int count = 1;
    if (!features.empty()) {
      // The element's box: once T^k carries its centre beyond the model's box grown by the
      // element's size, no copy can follow.
      const MeshVoxelGeometry& geometry = solver.geometry();
      Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
      for (std::uint32_t i : f.element) lo = lo.cwiseMin(geometry.Center(i)), hi = hi.cwiseMax(geometry.Center(i));
      // (voxel centres lie up to half a voxel off the surface the box is taken of)
      const Eigen::Vector3d centre = 0.5 * (lo + hi);
      const Eigen::Vector3d grow = (hi - lo).array() + geometry.voxel_size();
      RigidTransform power = T;
      for (int k = 1; k < options.max_count; ++k) {
        if (progress.was_interrupted()) return CancelledError("FindOneGrids: cancelled");
        const Eigen::Vector3d moved = power.Apply(centre);
        if ((moved.array() < (geometry.bbox_min() - grow).array()).any() ||
            (moved.array() > (geometry.bbox_max() + grow).array()).any())
          break;
        SYMSCAN_ASSIGN_OR_RETURN(const RSymmetry step, solver.Compute(power, progress));
        std::size_t kept = 0;
        for (std::uint32_t i : features) kept += step.symmetric[i];
        if (static_cast<double>(kept) < options.feature_fraction * static_cast<double>(features.size())) break;
        count = k + 1;
        power = T * power;
      }
    }
    f.grid.k = 1;
    f.grid.generators = {ops.transformation};
    f.grid.counts = {count};
    f.grid.insert_site = ops.insert_sites.front();
    f.grid.delete_site = ops.delete_sites.front();
    found.push_back(std::move(f));
  }
  // One grid per repetition: a generator that is a power of a simpler grid's (T^k, k up to its
  // count) repeats a coarser element of the same rows, and a generator whose first copy is the
  // same element with the same count (a glide reflection along a mirror-symmetric row) acts on
  // the model as the simpler one does.
  std::stable_sort(found.begin(), found.end(), [&](const Found& a, const Found& b) {
    return Simpler(transformations[a.grid.generators[0]], transformations[b.grid.generators[0]]);
  });
  const MeshVoxelGeometry& g = solver.geometry();
  const double tol = std::max(g.offset_tolerance(), 0.25 * g.voxel_size());
  std::vector<GrammarGrid> grids;
  std::vector<const Found*> kept;
  for (const Found& f : found) {
    const RigidTransform& T = transformations[f.grid.generators[0]];
    bool repeats = false;
    for (const Found* k : kept) {
      const RigidTransform& base = transformations[k->grid.generators[0]];
      if (f.grid.counts[0] == k->grid.counts[0] && Overlap(f.element, k->element) >= 0.9) repeats = true;
      RigidTransform power = base;
      for (int e = 1; e <= k->grid.counts[0] && !repeats; ++e, power = base * power)
        for (const RigidTransform& p : {power, power.Inverse()}) {
          // T = p, or T = p followed by a symmetry of the whole model.
          const RigidTransform rest = p.Inverse() * T;
          if (SameTransformation(rest, RigidTransform(), g.bbox_min(), g.bbox_max(), tol)) repeats = true;
          if (repeats || !std::any_of(transformations.begin(), transformations.end(), [&](const RigidTransform& c) {
                return SameTransformation(c, rest, g.bbox_min(), g.bbox_max(), tol);
              }))
            continue;
          SYMSCAN_ASSIGN_OR_RETURN(const RSymmetry whole, solver.Compute(rest, progress));
          repeats = static_cast<double>(whole.symmetric_count) >= 0.9 * static_cast<double>(g.size());
          if (repeats) break;
        }
      if (repeats) break;
    }
    if (repeats) continue;
    kept.push_back(&f);
    grids.push_back(f.grid);
    grids.back().id = static_cast<int>(grids.size()) - 1;
  }
  return grids;
}

}  // namespace symscan
