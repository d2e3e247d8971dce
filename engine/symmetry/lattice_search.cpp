#include "engine/symmetry/lattice_search.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <tbb/parallel_for.h>

#include "engine/symmetry/align_on_scan.h"

namespace symscan {

namespace {
constexpr std::size_t kAlignmentSamples = 256;  // urshape points that align a lattice instance

// k x step is a few cm off at large k: each instance is aligned on the scan (the urshape's
// points, AlignOnScan) and the candidate validated again under the aligned transforms, kept
// when it scores at least as well.
Status AlignLatticeInstances(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                             const LineFeatures& features, const ValidationOptions& validation,
                             const LatticeSearchOptions& options, SymmetryCandidate& best, Progress& progress) {
  if (options.scan_alignment_iterations <= 0 || !index.cloud.has_normals()) return Status::Ok();
  const double tolerance = validation.voxel_size_res * features.epsilon_res;
  const std::vector<ScanSample> samples = AlignmentSamples(index.cloud, best.validated.urshape_points, tolerance,
                                                           kAlignmentSamples);
  const ScanAlignmentOptions so{.iterations = options.scan_alignment_iterations, .reach = tolerance,
                                .max_normal_angle_deg = validation.max_normal_angle_deg};
  const auto& instances = best.validated.instances;
  std::vector<RigidTransform> aligned(instances.size() - 1);
  std::vector<char> moved(aligned.size(), 0);
  tbb::parallel_for(std::size_t{0}, aligned.size(), [&](std::size_t i) {
    aligned[i] = instances[i + 1];
    auto r = AlignOnScan(index.cloud, index.tree, samples, aligned[i], so);
    if (!r.ok() || !*r) return;
    if (((*r)->Apply(best.reference) - aligned[i].Apply(best.reference)).norm() > tolerance) return;
    aligned[i] = **r;
    moved[i] = 1;
  });
  if (std::count(moved.begin(), moved.end(), 1) == 0) return Status::Ok();
  auto r = ValidateDroppingWeakInstances(index, claimed, best.reference, aligned, features.epsilon_res, validation,
                                         options.min_instance_fraction, progress);
  if (!r.ok() && r.status().code() == StatusCode::kCancelled) return r.status();
  if (r.ok() && r->instances.size() >= 2 && r->urshape_voxels > 0 && r->score >= best.validated.score)
    best.validated = std::move(r).value();
  return Status::Ok();
}

}  // namespace

Status LatticeSearchOptions::Validate() const {
  SYMSCAN_RETURN_IF_ERROR(CheckRange("lattice_rounds", rounds, 0, 1000));
  if (seeds < 1) return InvalidArgumentError("LatticeSearchOptions.seeds must be >= 1");
  if (steps < 1) return InvalidArgumentError("LatticeSearchOptions.steps must be >= 1");
  if (max_multiple < 1) return InvalidArgumentError("LatticeSearchOptions.max_multiple must be >= 1");
  if (!(min_instance_fraction >= 0 && min_instance_fraction < 1)) return InvalidArgumentError("LatticeSearchOptions.min_instance_fraction must be in [0, 1)");
  if (scan_alignment_iterations < 0) return InvalidArgumentError("LatticeSearchOptions.scan_alignment_iterations must be >= 0");
  return Status::Ok();
}


StatusOr<SearchFind> FindLatticeCandidate(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                          const LineFeatures& features, const std::vector<RigidTransform>& steps,
                                          const ValidationOptions& validation, const LatticeSearchOptions& options,
                                          std::uint64_t seed, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!claimed.empty() && claimed.size() != index.cloud.size())
    return InvalidArgumentError("FindLatticeCandidate: claimed must have one entry per point");
  // Steps up to sign (k runs over both signs), most common first as given.
  std::vector<Eigen::Vector3d> dirs;
  const double tolerance = validation.voxel_size_res * features.epsilon_res;
  for (const RigidTransform& s : steps) {
    if (dirs.size() >= options.steps) break;
    const Eigen::Vector3d t = s.translation();
    if (t.norm() < tolerance) continue;
    bool known = false;
    for (const auto& d : dirs) known = known || (d - t).norm() < tolerance || (d + t).norm() < tolerance;
    if (!known) dirs.push_back(t);
  }
  if (dirs.empty() || index.cloud.size() == 0) return SearchFind{};
  // Seeds: feature-line samples on unclaimed geometry, the first `seeds` of a seeded shuffle
  // (only those are looked up: a city block has a million line samples).
  std::vector<std::uint32_t> order(features.lines.size()), free_lines;
  for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 0x51ED);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<Neighbor> nb;
  for (std::uint32_t i : order) {
    if (free_lines.size() >= static_cast<std::size_t>(options.seeds)) break;
    index.tree.Knn(features.lines[i].position, 1, nb);
    if (nb.empty() || (!claimed.empty() && claimed[nb[0].first] >= 0)) continue;
    free_lines.push_back(i);
  }
  if (free_lines.empty()) return SearchFind{};
  const Bounds b = ComputeBounds(index.cloud.positions);
  const Eigen::Vector3d lo = b.min.cast<double>() - Eigen::Vector3d::Constant(tolerance);
  const Eigen::Vector3d hi = b.max.cast<double>() + Eigen::Vector3d::Constant(tolerance);
  std::vector<SeededTransforms> jobs;
  for (std::uint32_t l : free_lines) {
    const Eigen::Vector3d p = features.lines[l].position.cast<double>();
    for (const auto& d : dirs) {
      SeededTransforms job{p, {}};
      for (int k = -options.max_multiple; k <= options.max_multiple; ++k) {
        const Eigen::Vector3d q = p + static_cast<double>(k) * d;
        if (k == 0 || (q.array() < lo.array()).any() || (q.array() > hi.array()).any()) continue;
        job.transforms.push_back(RigidTransform::Translation(static_cast<double>(k) * d));
      }
      if (!job.transforms.empty()) jobs.push_back(std::move(job));
    }
  }
  SYMSCAN_ASSIGN_OR_RETURN(SeededValidation seeded,
                           ValidateBestSeeded(index, claimed, jobs, features.epsilon_res, validation, options.min_instance_fraction,
                                              progress, options.keep_disjoint));
  SearchFind found;
  if (!seeded.best) return found;
  if (options.keep_disjoint) found.disjoint = DisjointRunnersUp(seeded.best->validated, seeded.runners_up, jobs);
  SYMSCAN_RETURN_IF_ERROR(AlignLatticeInstances(index, claimed, features, validation, options, *seeded.best, progress));
  found.best = std::move(seeded.best);
  return found;
}

StatusOr<std::optional<SymmetryCandidate>> ValidateLatticeJob(const ValidationIndex& index,
                                                              const std::vector<std::int32_t>& claimed,
                                                              const LineFeatures& features, const SeededTransforms& job,
                                                              const ValidationOptions& validation,
                                                              const LatticeSearchOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (job.transforms.empty()) return InvalidArgumentError("ValidateLatticeJob: the job has no transform");
  SymmetryCandidate c;
  c.lines.base0 = UINT32_MAX;  // no base
  c.reference = job.reference;
  SYMSCAN_ASSIGN_OR_RETURN(c.validated, ValidateDroppingWeakInstances(index, claimed, job.reference, job.transforms,
                                                                      features.epsilon_res, validation,
                                                                      options.min_instance_fraction, progress));
  if (c.validated.instances.size() < 2 || c.validated.urshape_voxels == 0) return std::optional<SymmetryCandidate>{};
  SYMSCAN_RETURN_IF_ERROR(AlignLatticeInstances(index, claimed, features, validation, options, c, progress));
  return std::optional<SymmetryCandidate>{std::move(c)};
}

}  // namespace symscan
