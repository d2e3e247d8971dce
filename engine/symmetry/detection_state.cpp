#include "engine/symmetry/detection_state.h"

#include <algorithm>
#include <cmath>

#include <spdlog/spdlog.h>

namespace symscan {

namespace {

// The free-point tree (ValidationIndex::free_tree) is rebuilt once this share of its points
// has been claimed: often enough that fits in claimed regions visit few owned points, rarely
// enough that the rebuilds cost a small part of validation.
constexpr double kFreeRebuildFraction = 0.2;
constexpr std::size_t kLatticeSteps = 6;        // most common steps handed to refinement
constexpr std::size_t kRelationNeighbours = 8;  // instance maps per instance, for completion

InnerLoopOptions SeededInner(const SymmetryDetectionOptions& o) {
  InnerLoopOptions inner = o.inner;
  inner.seed = o.seed;
  return inner;
}

CandidateLoopOptions CandidatesWithMinPoints(const SymmetryDetectionOptions& o) {
  CandidateLoopOptions c = o.candidates;
  c.min_points = o.min_points;
  return c;
}

RefinementOptions RefinementWithTolerance(const SymmetryDetectionOptions& o) {
  RefinementOptions r = o.refinement;
  r.same_map_feat = o.relation_tolerance_feat;
  return r;
}

Eigen::Vector3d BoxCentre(const PointCloud& cloud) {
  const Bounds b = ComputeBounds(cloud.positions);
  return (0.5f * (b.min + b.max)).cast<double>();
}

// Whether two pairs of instances are related by the same pure translation (within `tolerance`
// at `reference`, up to sign): the instances sit on a lattice. Copies placed at random (a
// glyph plate) relate two pairs by one step only by chance.
bool RepeatsAStep(const std::vector<RigidTransform>& instances, const Eigen::Vector3d& reference, double tolerance) {
  std::vector<Eigen::Vector3d> steps;
  for (std::size_t i = 0; i < instances.size(); ++i)
    for (std::size_t j = i + 1; j < instances.size(); ++j) {
      const RigidTransform m = instances[j] * instances[i].Inverse();
      if (!IsTranslation(m)) continue;
      const Eigen::Vector3d d = m.Apply(reference) - reference;
      for (const auto& e : steps)
        if ((e - d).norm() < tolerance || (e + d).norm() < tolerance) return true;
      steps.push_back(d);
    }
  return false;
}

// Translations between neighbouring instances (each instance and its nearest), merged within
// `tolerance` at `reference` into their mean and counted, into `steps`.
void CollectLatticeSteps(const ValidatedSymmetry& v, const Eigen::Vector3d& reference, double tolerance,
                         std::vector<std::pair<RigidTransform, int>>& steps) {
  const auto& t = v.instances;
  const std::vector<std::size_t> nearest = NearestInstances(t, reference);
  for (std::size_t i = 0; i < t.size(); ++i) {
    const std::size_t j_best = nearest[i];
    if (j_best == i) continue;
    const RigidTransform step = t[j_best] * t[i].Inverse();
    if (!IsTranslation(step)) continue;
    bool merged = false;
    for (auto& [s, n] : steps) {
      if ((s.translation() - step.translation()).norm() > tolerance) continue;
      // The running mean: lattice search multiplies a step by up to max_multiple, so a 2 cm
      // error of one pair's step would put the 5th instance 10 cm off.
      s = RigidTransform::Translation((s.translation() * n + step.translation()) / (n + 1.0));
      ++n;
      merged = true;
      break;
    }
    if (!merged) steps.emplace_back(RigidTransform::Translation(step.translation()), 1);
  }
}

}  // namespace

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

DetectionState::DetectionState(const PointCloud& cloud_in, const KdTree& tree_in, const LineFeatures& features_in,
                               const SymmetryDetectionOptions& options_in, Progress& progress_in)
    : cloud(cloud_in),
      tree(tree_in),
      features(features_in),
      options(options_in),
      progress(progress_in),
      inner(SeededInner(options_in)),
      candidates(CandidatesWithMinPoints(options_in)),
      refinement(RefinementWithTolerance(options_in)),
      matcher(features_in, inner),
      centre(BoxCentre(cloud_in)),
      same_map(options_in.relation_tolerance_feat * features_in.epsilon_feat),
      same_angle(options_in.same_rotation_deg * M_PI / 180.0),
      voxel(options_in.validation.voxel_size_res * features_in.epsilon_res) {
  out.point_symmetry.assign(cloud.size(), -1);
  out.point_instance.assign(cloud.size(), -1);
  out.funnel.bases = features.bases.size();
  usable.assign(features.bases.size(), 1);
}

StatusOr<std::unique_ptr<DetectionState>> DetectionState::Create(const PointCloud& cloud, const KdTree& tree,
                                                                 const LineFeatures& features,
                                                                 const SymmetryDetectionOptions& options, Progress& progress) {
  std::unique_ptr<DetectionState> s(new DetectionState(cloud, tree, features, options, progress));
  SYMSCAN_ASSIGN_OR_RETURN(s->index, BuildValidationIndex(cloud, tree, options.validation, features.epsilon_res,
                                                          options.seed + kValidationIndexSalt));
  return s;
}

void DetectionState::AddRelations(const SymmetryCandidate& c, int symmetry, bool raise_support) {
  const auto& v = c.validated;
  if (v.instance_points.empty() || v.instance_points[0] == 0) return;
  for (std::size_t i = 1; i < v.instances.size(); ++i) {
    const double support = std::min(1.0, static_cast<double>(v.instance_points[i]) / static_cast<double>(v.instance_points[0]));
    if (support <= 0) continue;
    const RigidTransform& t = v.instances[i];
    bool merged = false;
    for (auto& r : out.relations) {
      if (r.transform.is_reflection() != t.is_reflection()) continue;
      if (r.transform.RotationAngleTo(t) > same_angle) continue;
      if ((r.transform.Apply(centre) - t.Apply(centre)).norm() > same_map) continue;
      if (raise_support && support > r.support) r.support = support;
      if (symmetry >= 0 && r.symmetry < 0) r.symmetry = symmetry;  // the first symmetry it became part of
      merged = true;
      break;
    }
    if (!merged) out.relations.push_back({t, support, symmetry});
  }
}

bool DetectionState::IsGlobal(const ValidatedSymmetry& v) const {
  return v.instances.size() <= 2 && options.max_global_fraction < 1 &&
         static_cast<double>(CoveredPoints(v)) > options.max_global_fraction * static_cast<double>(cloud.size());
}

void DetectionState::Keep(const SymmetryCandidate& c, const RefinementStats& stats, int id, SymmetrySource source) {
  DetectedSymmetry s;
  s.found_by = source;
  s.base0 = c.lines.base0;
  s.reference = c.reference;
  s.instances = c.validated.instances;
  s.instance_points = c.validated.instance_points;
  s.urshape_points = c.validated.urshape_points;
  s.urshape_voxels = c.validated.urshape_voxels;
  s.filled_voxels = c.validated.filled_voxels;
  s.score = c.validated.score;
  s.line_score = c.lines.score;
  s.refinement = stats;
  const PointLabels& labels = c.validated.point_instance;
  for (std::size_t e = 0; e < labels.labelled(); ++e) {
    out.point_symmetry[labels.points()[e]] = id;
    out.point_instance[labels.points()[e]] = labels.labels()[e];
  }
  out.symmetries.push_back(std::move(s));
  // Claims only grow from here on (completion takes back only what it claimed itself), as the
  // free-point tree requires.
  if (!options.free_point_trees) return;
  const auto t0 = std::chrono::steady_clock::now();
  auto rebuilt = RefreshFreePoints(*index, out.point_symmetry, kFreeRebuildFraction);
  if (rebuilt.ok() && *rebuilt) {
    const double dt = SecondsSince(t0);
    out.validation_s += dt;
    spdlog::debug("detect: free-point tree rebuilt over {} points in {:.3f} s", index->free_points.size(), dt);
  } else if (!rebuilt.ok()) {
    spdlog::warn("detect: {}", rebuilt.status().message());
  }
}

Status DetectionState::Record(const SymmetryCandidate& c, const RefinementStats& stats, int id, SymmetrySource source) {
  Keep(c, stats, id, source);
  CollectLatticeSteps(c.validated, c.reference, voxel, lattice);
  RelationsBetweenInstances(c.validated.instances, c.reference, centre, voxel, kRelationNeighbours, instance_relations);
  // Early completion: a symmetry on a lattice is completed as soon as it is kept, with the maps
  // known by then.
  const DetectedSymmetry& d = out.symmetries[static_cast<std::size_t>(id)];
  if (!options.early_completion || !RepeatsAStep(d.instances, d.reference, voxel)) return Status::Ok();
  return Complete(static_cast<std::size_t>(id), CompletionMapsNow());
}

void DetectionState::VisitClaimedBases() {
  std::vector<Neighbor> nb;
  for (std::size_t i = 0; i < features.bases.size(); ++i) {
    if (!usable[i]) continue;
    tree.Knn(features.bases[i].corner, 1, nb);
    if (!nb.empty() && out.point_symmetry[nb[0].first] >= 0) usable[i] = 0;
  }
}

std::vector<RigidTransform> DetectionState::TopSteps() const {
  auto sorted = lattice;
  std::stable_sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  std::vector<RigidTransform> steps;
  for (std::size_t i = 0; i < sorted.size() && i < kLatticeSteps; ++i) steps.push_back(sorted[i].first);
  return steps;
}

std::vector<RigidTransform> DetectionState::CompletionMapsNow() {
  std::stable_sort(instance_relations.begin(), instance_relations.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  return CompletionMaps(instance_relations, centre, voxel, options.completion.doubled_steps);
}

Status DetectionState::Complete(std::size_t id, const std::vector<RigidTransform>& maps) {
  const auto t0 = std::chrono::steady_clock::now();
  DetectedSymmetry& d = out.symmetries[id];
  // Every segment was compared with the group's representative already.
  if (d.found_by == SymmetrySource::kSegmentCopies && !options.segments.complete) return Status::Ok();
  SYMSCAN_ASSIGN_OR_RETURN(const CompletionResult result,
                           CompleteInstances(cloud, tree, matcher, maps, voxel, options.validation.max_normal_angle_deg, same_map,
                                             options.completion,
                                             {.id = static_cast<int>(id), .base0 = d.base0, .reference = d.reference,
                                              .urshape_points = &d.urshape_points, .instances = &d.instances,
                                              .instance_points = &d.instance_points},
                                             out.point_symmetry, out.point_instance, progress));
  d.instances.insert(d.instances.end(), result.instances.begin(), result.instances.end());
  d.instance_points.insert(d.instance_points.end(), result.instance_points.begin(), result.instance_points.end());
  out.completion_s += SecondsSince(t0);
  const std::size_t added = result.instances.size();
  d.added_by_completion += added;
  const CompletionStats& stats = result.stats;
  spdlog::debug("detect: completion of symmetry {} tried {} placements: {} screened out, {} unaligned, {} unsupported, {} too "
                "small, {} added", id, stats.tried, stats.screened_out, stats.unaligned, stats.unsupported, stats.too_small,
                stats.added);
  if (added > 0) {
    d.score = SymmetryScore(d.urshape_voxels, d.instances.size(), options.validation);
    spdlog::debug("detect: completion added {} instances to symmetry {} (now {})", added, id, d.instances.size());
  }
  return Status::Ok();
}

}  // namespace symscan
