#include "engine/symmetry/detect_symmetries.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <spdlog/spdlog.h>

namespace symscan {

Status SymmetryDetectionOptions::Validate() const {
  SYMSCAN_RETURN_IF_ERROR(inner.Validate());
  SYMSCAN_RETURN_IF_ERROR(validation.Validate());
  SYMSCAN_RETURN_IF_ERROR(candidates.Validate());
  SYMSCAN_RETURN_IF_ERROR(refinement.Validate());
  if (!(relation_tolerance_feat > 0 && relation_tolerance_feat <= 100))
    return InvalidArgumentError("SymmetryDetectionOptions.relation_tolerance_feat must be in (0, 100]");
  if (!(same_rotation_deg > 0 && same_rotation_deg <= 45))
    return InvalidArgumentError("SymmetryDetectionOptions.same_rotation_deg must be in (0, 45]");
  SYMSCAN_RETURN_IF_ERROR(lattice.Validate());
  SYMSCAN_RETURN_IF_ERROR(mirror.Validate());
  SYMSCAN_RETURN_IF_ERROR(completion.Validate());
  SYMSCAN_RETURN_IF_ERROR(gap_closing.Validate());
  if (max_outer < 1) return InvalidArgumentError("max_outer must be >= 1");
  if (min_points < 1) return InvalidArgumentError("min_points must be >= 1");
  if (max_failed_rounds < 1) return InvalidArgumentError("max_failed_rounds must be >= 1");
  if (search_failed_rounds < 1) return InvalidArgumentError("search_failed_rounds must be >= 1");
  if (!(max_global_fraction > 0 && max_global_fraction <= 1)) return InvalidArgumentError("max_global_fraction must be in (0, 1]");
  return Status::Ok();
}

const char* SymmetrySourceName(SymmetrySource s) {
  switch (s) {
    case SymmetrySource::kOuterLoop: return "outer_loop";
    case SymmetrySource::kOuterRunnerUp: return "outer_runner_up";
    case SymmetrySource::kLattice: return "lattice";
    case SymmetrySource::kLatticeRunnerUp: return "lattice_runner_up";
    case SymmetrySource::kMirror: return "mirror";
    case SymmetrySource::kDeferredGlobal: return "deferred_global";
  }
  return "unknown";
}

namespace {

// Salts that give each randomized stage its own stream from the one --seed.
constexpr std::uint64_t kValidationIndexSalt = 17;  // the plane-fit subset
constexpr std::uint64_t kRoundSeedFactor = 7919;    // outer round r: seed x 7919 + r
constexpr std::uint64_t kLatticeSalt = 104729;      // lattice search r: seed x 7919 + 104729 + r
constexpr std::uint64_t kMirrorSeedFactor = 31;     // mirror search r: seed x 31 + r

// `raise_support`: whether a relation already known takes this candidate's support when higher
// (a mirror-search find re-finds a verified mirror on a small element: its support says how
// much of that element, not of the scan, the mirror explains).
void AddRelations(const SymmetryCandidate& c, int symmetry, const Eigen::Vector3d& centre, double tolerance, double same_angle,
                  std::vector<SymmetryRelation>& out, bool raise_support = true) {
  const auto& v = c.validated;
  if (v.instance_points.empty() || v.instance_points[0] == 0) return;
  for (std::size_t i = 1; i < v.instances.size(); ++i) {
    const double support = std::min(1.0, static_cast<double>(v.instance_points[i]) / static_cast<double>(v.instance_points[0]));
    if (support <= 0) continue;
    const RigidTransform& t = v.instances[i];
    bool merged = false;
    for (auto& r : out) {
      if (r.transform.is_reflection() != t.is_reflection()) continue;
      if (r.transform.RotationAngleTo(t) > same_angle) continue;
      if ((r.transform.Apply(centre) - t.Apply(centre)).norm() > tolerance) continue;
      if (raise_support && support > r.support) r.support = support;
      if (symmetry >= 0 && r.symmetry < 0) r.symmetry = symmetry;  // the first symmetry it became part of
      merged = true;
      break;
    }
    if (!merged) out.push_back({t, support, symmetry});
  }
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

// The free-point tree (ValidationIndex::free_tree) is rebuilt once this share of its points
// has been claimed: often enough that fits in claimed regions visit few owned points, rarely
// enough that the rebuilds cost a small part of validation.
constexpr double kFreeRebuildFraction = 0.2;
constexpr std::size_t kLatticeSteps = 6;  // most common steps handed to refinement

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

StatusOr<SymmetryDetection> DetectSymmetries(const PointCloud& cloud, const KdTree& tree, const LineFeatures& features,
                                             const SymmetryDetectionOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  SymmetryDetection out;
  out.point_symmetry.assign(cloud.size(), -1);
  out.point_instance.assign(cloud.size(), -1);
  std::vector<char> usable(features.bases.size(), 1);
  out.funnel.bases = features.bases.size();
  InnerLoopOptions inner = options.inner;  // the matcher keeps a reference
  inner.seed = options.seed;
  CandidateLoopOptions candidates = options.candidates;
  candidates.min_points = options.min_points;
  const LineMatcher matcher(features, inner);
  SYMSCAN_ASSIGN_OR_RETURN(const auto index, BuildValidationIndex(cloud, tree, options.validation, features.epsilon_res, options.seed + kValidationIndexSalt));
  const Bounds b = ComputeBounds(cloud.positions);
  const Eigen::Vector3d centre = (0.5f * (b.min + b.max)).cast<double>();
  const double same_map = options.relation_tolerance_feat * features.epsilon_feat;
  const double same_angle = options.same_rotation_deg * M_PI / 180.0;
  RefinementOptions refinement = options.refinement;
  refinement.same_map_feat = options.relation_tolerance_feat;
  int failed_rounds = 0;
  auto keep = [&](const SymmetryCandidate& best, const RefinementStats& stats, int id, SymmetrySource source) {
    DetectedSymmetry s;
    s.found_by = source;
    s.base0 = best.lines.base0;
    s.reference = best.reference;
    s.instances = best.validated.instances;
    s.instance_points = best.validated.instance_points;
    s.urshape_points = best.validated.urshape_points;
    s.urshape_voxels = best.validated.urshape_voxels;
    s.filled_voxels = best.validated.filled_voxels;
    s.score = best.validated.score;
    s.line_score = best.lines.score;
    s.refinement = stats;
    const PointLabels& labels = best.validated.point_instance;
    for (std::size_t e = 0; e < labels.labelled(); ++e) {
      out.point_symmetry[labels.points()[e]] = id;
      out.point_instance[labels.points()[e]] = labels.labels()[e];
    }
    out.symmetries.push_back(std::move(s));
    // Claims only grow from here on (completion takes back only what it claimed itself), as
    // the free-point tree requires.
    if (!options.free_point_trees) return;
    const auto t0 = std::chrono::steady_clock::now();
    auto rebuilt = RefreshFreePoints(*index, out.point_symmetry, kFreeRebuildFraction);
    if (rebuilt.ok() && *rebuilt) {
      const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      out.validation_s += dt;
      spdlog::debug("detect: free-point tree rebuilt over {} points in {:.3f} s", index->free_points.size(), dt);
    } else if (!rebuilt.ok()) {
      spdlog::warn("detect: {}", rebuilt.status().message());
    }
  };
  std::vector<SymmetryCandidate> deferred;  // global symmetries, revisited after the search
  std::vector<std::pair<RigidTransform, int>> lattice;  // steps of the kept symmetries, counted
  // Maps between instances of the kept symmetries, for completion; most seen first.
  constexpr std::size_t kRelationNeighbours = 8;
  std::vector<std::pair<RigidTransform, int>> instance_relations;
  auto collect_relations = [&](const SymmetryCandidate& c) {
    RelationsBetweenInstances(c.validated.instances, c.reference, centre, options.validation.voxel_size_res * features.epsilon_res,
                              kRelationNeighbours, instance_relations);
  };
  auto completion_maps = [&] {
    std::stable_sort(instance_relations.begin(), instance_relations.end(),
                     [](const auto& a, const auto& b) { return a.second > b.second; });
    return CompletionMaps(instance_relations, centre, options.validation.voxel_size_res * features.epsilon_res,
                          options.completion.doubled_steps);
  };
  auto top_steps = [&] {
    auto sorted = lattice;
    std::stable_sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
    std::vector<RigidTransform> out;
    for (std::size_t i = 0; i < sorted.size() && i < kLatticeSteps; ++i) out.push_back(sorted[i].first);
    return out;
  };
  auto complete = [&](std::size_t id, const std::vector<RigidTransform>& maps) -> Status {
    const auto t0 = std::chrono::steady_clock::now();
    DetectedSymmetry& d = out.symmetries[id];
    CompletionStats stats;
    SYMSCAN_ASSIGN_OR_RETURN(const std::size_t added,
                             CompleteInstances(cloud, tree, matcher, maps, options.validation.voxel_size_res * features.epsilon_res,
                                               options.validation.max_normal_angle_deg, same_map, options.completion,
                                               {.id = static_cast<int>(id), .base0 = d.base0, .reference = d.reference,
                                                .urshape_points = &d.urshape_points, .instances = &d.instances,
                                                .instance_points = &d.instance_points},
                                               out.point_symmetry, out.point_instance, progress, &stats));
    out.completion_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    d.added_by_completion += added;
    spdlog::debug("detect: completion of symmetry {} tried {} placements: {} screened out, {} unaligned, {} unsupported, {} too "
                  "small, {} added", id, stats.tried, stats.screened_out, stats.unaligned, stats.unsupported, stats.too_small,
                  stats.added);
    if (added > 0) {
      d.score = SymmetryScore(d.urshape_voxels, d.instances.size(), options.validation);
      spdlog::debug("detect: completion added {} instances to symmetry {} (now {})", added, id, d.instances.size());
    }
    return Status::Ok();
  };
  // Early completion (SymmetryDetectionOptions::early_completion): a symmetry on a lattice is
  // completed as soon as it is kept, with the maps known by then.
  auto complete_early = [&](std::size_t id) -> Status {
    const DetectedSymmetry& d = out.symmetries[id];
    if (!options.early_completion || !RepeatsAStep(d.instances, d.reference, options.validation.voxel_size_res * features.epsilon_res))
      return Status::Ok();
    return complete(id, completion_maps());
  };
  for (int round = 0; round < options.max_outer; ++round) {
    out.outer_rounds = round + 1;
    if (std::count(usable.begin(), usable.end(), 1) < 2) break;
    const std::uint64_t seed = options.seed * kRoundSeedFactor + static_cast<std::uint64_t>(round);
    SYMSCAN_ASSIGN_OR_RETURN(auto loop, RunCandidateLoop(*index, out.point_symmetry, matcher, usable, options.validation,
                                                         candidates, seed, progress));
    out.inner_loop_s += loop.inner_loop_s;
    out.validation_s += loop.validation_s;
    out.funnel.line_candidates += loop.line_candidates;
    out.funnel.validations += loop.validations;
    out.funnel.grew += loop.all.size();
    out.funnel.evidence_rejected += loop.evidence_rejected;
    for (std::uint32_t b : loop.failed_bases) usable[b] = 0;
    if (!loop.best) {
      // No validated candidate this round: another round samples other bases and trials.
      spdlog::debug("detect: round {}: no validated candidate ({} usable bases, {} candidates validated)", round,
                    std::count(usable.begin(), usable.end(), 1), loop.all.size());
      if (++failed_rounds >= options.max_failed_rounds) break;
      continue;
    }
    SymmetryCandidate best = *loop.best;
    const auto t_refine = std::chrono::steady_clock::now();
    SYMSCAN_ASSIGN_OR_RETURN(auto stats, RefineSymmetry(*index, out.point_symmetry, features, matcher, usable, options.inner,
                                                        options.validation, refinement, seed, best, progress,
                                                        top_steps()));
    const double refine_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_refine).count();
    out.refinement_s += refine_s;
    const std::size_t covered = CoveredPoints(best.validated);
    const bool global = best.validated.instances.size() <= 2 && options.max_global_fraction < 1 &&
                        static_cast<double>(covered) > options.max_global_fraction * static_cast<double>(cloud.size());
    const int id = covered >= options.min_points && !global ? static_cast<int>(out.symmetries.size()) : -1;
    out.funnel.largest_cover = std::max(out.funnel.largest_cover, covered);
    if (id < 0 && !global) ++out.funnel.below_min_points;
    if (global) {
      ++out.funnel.deferred_global;
      spdlog::debug("detect: round {}: a 2-instance symmetry covering {} of {} points is kept as a relation only", round, covered, cloud.size());
      deferred.push_back(best);
    }
    spdlog::debug("detect: round {}: best of {} candidates has {} instances covering {} points ({}), urshape {} voxels "
                  "({} filled), {} added by refinement; inner loops {:.2f} s, validation {:.2f} s, refinement {:.2f} s",
                  round, loop.all.size(), best.validated.instances.size(), covered,
                  id >= 0 ? "kept" : (global ? "deferred as global" : "below min_points"), best.validated.urshape_voxels, best.validated.filled_voxels,
                  stats.added_by_bases + stats.added_by_prediction + stats.added_by_lattice, loop.inner_loop_s, loop.validation_s, refine_s);
    for (const auto& c : loop.all) AddRelations(c, -1, centre, same_map, same_angle, out.relations);
    AddRelations(best, id, centre, same_map, same_angle, out.relations);
    if (id < 0) {
      // One RanSaC round can be unlucky: only `max_failed_rounds` in a row end the loop. The
      // failed candidate's bases are visited so the next round samples elsewhere.
      if (++failed_rounds >= options.max_failed_rounds) break;  // nothing left that covers enough points
      usable[best.lines.base0] = 0;
      for (const auto& m : best.lines.matches) usable[m.base] = 0;
      continue;
    }
    failed_rounds = 0;
    auto keep_round = [&](const SymmetryCandidate& c, const RefinementStats& st, int cid, SymmetrySource source) -> Status {
      keep(c, st, cid, source);
      CollectLatticeSteps(c.validated, c.reference, options.validation.voxel_size_res * features.epsilon_res, lattice);
      collect_relations(c);
      return complete_early(static_cast<std::size_t>(cid));
    };
    SYMSCAN_RETURN_IF_ERROR(keep_round(best, stats, id, SymmetrySource::kOuterLoop));
    // The round's other candidates on disjoint points (CandidateLoopOptions::keep_disjoint),
    // each validated again on the claims now and refined as the winner was.
    std::size_t extra = 0;
    for (std::size_t k = 0; k < loop.disjoint.size(); ++k) {
      const SymmetryCandidate& runner_up = loop.all[loop.disjoint[k]];
      const auto t_again = std::chrono::steady_clock::now();
      auto again = ValidateLineCandidate(*index, out.point_symmetry, features, runner_up.lines, options.validation, candidates,
                                         progress);
      out.validation_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_again).count();
      if (!again.ok()) {
        if (again.status().code() == StatusCode::kCancelled) return again.status();
        continue;  // e.g. no instance claims enough points any more
      }
      SymmetryCandidate c = std::move(again).value();
      if (c.validated.instances.size() < 2 || CoveredPoints(c.validated) < options.min_points) continue;
      const auto t_prune = std::chrono::steady_clock::now();
      SYMSCAN_RETURN_IF_ERROR(PruneBlockingInstances(*index, out.point_symmetry, features, options.validation, candidates, c, progress));
      out.validation_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_prune).count();
      const auto t_refine_again = std::chrono::steady_clock::now();
      SYMSCAN_ASSIGN_OR_RETURN(auto st, RefineSymmetry(*index, out.point_symmetry, features, matcher, usable, options.inner,
                                                       options.validation, refinement, seed + 1 + k, c, progress,
                                                       top_steps()));
      out.refinement_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_refine_again).count();
      const std::size_t c_covered = CoveredPoints(c.validated);
      const bool c_global = c.validated.instances.size() <= 2 && options.max_global_fraction < 1 &&
                            static_cast<double>(c_covered) > options.max_global_fraction * static_cast<double>(cloud.size());
      const bool weak = c.validated.score < candidates.disjoint_min_score_fraction * best.validated.score;
      spdlog::debug("detect: round {}: disjoint runner-up from base {}: {} instances covering {} points, score {:.3g} "
                    "(the winner's {:.3g}){}", round, c.lines.base0, c.validated.instances.size(), c_covered,
                    c.validated.score, best.validated.score,
                    c_covered < options.min_points || c_global || weak ? " (left for a later round)" : " (kept)");
      if (c_covered < options.min_points || c_global || weak) continue;  // a later round may find it again
      const int cid = static_cast<int>(out.symmetries.size());
      AddRelations(c, cid, centre, same_map, same_angle, out.relations);
      SYMSCAN_RETURN_IF_ERROR(keep_round(c, st, cid, SymmetrySource::kOuterRunnerUp));
      usable[c.lines.base0] = 0;
      ++extra;
    }
    if (!loop.disjoint.empty())
      spdlog::debug("detect: round {}: {} of {} disjoint runners-up kept", round, extra, loop.disjoint.size());
    // Bases on claimed geometry are visited.
    std::vector<Neighbor> nb;
    for (std::size_t i = 0; i < features.bases.size(); ++i) {
      if (!usable[i]) continue;
      tree.Knn(features.bases[i].corner, 1, nb);
      if (!nb.empty() && out.point_symmetry[nb[0].first] >= 0) usable[i] = 0;
    }
    usable[best.lines.base0] = 0;
    if (progress.was_interrupted()) return CancelledError("DetectSymmetries: cancelled");
  }
  // Lattice search (beyond the thesis): element types without bases, under the steps of the
  // symmetries found.
  for (int round = 0, lattice_failed = 0; round < options.lattice.rounds && !lattice.empty(); ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<SeededTransforms> disjoint;
    SYMSCAN_ASSIGN_OR_RETURN(auto found, FindLatticeCandidate(*index, out.point_symmetry, features, top_steps(), options.validation,
                                                              options.lattice, options.seed * kRoundSeedFactor + kLatticeSalt + static_cast<std::uint64_t>(round),
                                                              progress, options.lattice.keep_disjoint ? &disjoint : nullptr));
    out.validation_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::size_t covered = found ? CoveredPoints(found->validated) : 0;
    spdlog::debug("detect: lattice search {}: {} instances covering {} points{}", round, found ? found->validated.instances.size() : 0,
                  covered, covered >= options.min_points ? " (kept)" : " (below min_points)");
    if (covered < options.min_points) {
      // Seeds are random: like the outer loop, only search_failed_rounds in a row end the search.
      if (++lattice_failed >= options.search_failed_rounds) break;
      continue;
    }
    lattice_failed = 0;
    auto keep_lattice = [&](const SymmetryCandidate& c, SymmetrySource source) -> Status {
      const int id = static_cast<int>(out.symmetries.size());
      AddRelations(c, id, centre, same_map, same_angle, out.relations);
      keep(c, RefinementStats{}, id, source);
      CollectLatticeSteps(c.validated, c.reference, options.validation.voxel_size_res * features.epsilon_res, lattice);
      collect_relations(c);
      return complete_early(static_cast<std::size_t>(id));
    };
    SYMSCAN_RETURN_IF_ERROR(keep_lattice(*found, SymmetrySource::kLattice));
    // The other candidates on disjoint points, validated again on the claims now.
    std::size_t extra = 0;
    for (const SeededTransforms& job : disjoint) {
      const auto t1 = std::chrono::steady_clock::now();
      SYMSCAN_ASSIGN_OR_RETURN(auto c, ValidateLatticeJob(*index, out.point_symmetry, features, job, options.validation,
                                                          options.lattice, progress));
      out.validation_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
      if (!c || CoveredPoints(c->validated) < options.min_points) continue;
      SYMSCAN_RETURN_IF_ERROR(keep_lattice(*c, SymmetrySource::kLatticeRunnerUp));
      ++extra;
    }
    if (!disjoint.empty()) spdlog::debug("detect: lattice search {}: {} of {} disjoint runners-up kept", round, extra, disjoint.size());
  }
  // Mirror search (beyond the thesis): unique self-symmetric elements (a door) under the
  // verified reflections, on what is still unclaimed.
  {
    std::vector<std::pair<RigidTransform, double>> verified;
    for (const auto& r : out.relations) verified.emplace_back(r.transform, r.support);
    const std::vector<RigidTransform> mirrors = VerifiedMirrors(verified, options.mirror);
    // The kept 2-instance reflection about the same plane as the find's that covers more than
    // 1 / merge_fraction x its points and that it touches (merge_min_contact of its points
    // within a validation voxel of that symmetry's), or -1. Other elements under the same plane
    // (a facade's windows mirrored about its middle) stay symmetries of their own.
    auto merge_target = [&](const SymmetryCandidate& found) {
      const RigidTransform& m = found.validated.instances[1];
      if (options.mirror.merge_fraction <= 0 || !m.is_reflection()) return -1;
      const std::size_t covered = CoveredPoints(found.validated);
      const float reach = static_cast<float>(options.validation.voxel_size_res * features.epsilon_res);
      std::vector<Neighbor> nb;
      for (std::size_t id = 0; id < out.symmetries.size(); ++id) {
        const DetectedSymmetry& s = out.symmetries[id];
        if (s.instances.size() != 2 || !s.instances[1].is_reflection()) continue;
        const RigidTransform& t = s.instances[1];  // instance 0 is the identity
        if (t.RotationAngleTo(m) > same_angle || (t.Apply(centre) - m.Apply(centre)).norm() > same_map) continue;
        const double own = static_cast<double>(s.instance_points[0] + s.instance_points[1]);
        if (static_cast<double>(covered) >= options.mirror.merge_fraction * own) continue;
        std::size_t touching = 0;
        for (std::uint32_t p : found.validated.point_instance.points()) {
          tree.Radius(cloud.positions[p], reach, nb);
          touching += std::any_of(nb.begin(), nb.end(), [&](const Neighbor& x) { return out.point_symmetry[x.first] == static_cast<std::int32_t>(id); });
        }
        const double contact = static_cast<double>(touching) / static_cast<double>(std::max<std::size_t>(1, covered));
        spdlog::debug("detect: a mirror-search find of {} points under symmetry {}'s mirror touches it with {:.2f} of its points",
                      covered, id, contact);
        if (contact >= options.mirror.merge_min_contact) return static_cast<int>(id);
      }
      return -1;
    };
    // The find's points join symmetry `id`'s instances: those on the side of the plane where
    // its urshape lies go to instance 0.
    auto merge_mirror = [&](const SymmetryCandidate& found, int id) {
      DetectedSymmetry& s = out.symmetries[static_cast<std::size_t>(id)];
      const RigidTransform& m = s.instances[1];
      // m(x) = R x + t with R = I - 2 n n^T; 0 and m(0) = t are mirror images, so t / 2 is on the plane.
      const Eigen::Matrix3d nn = 0.5 * (Eigen::Matrix3d::Identity() - m.linear());
      Eigen::Index col = 0;
      nn.colwise().norm().maxCoeff(&col);
      const Eigen::Vector3d n = nn.col(col).normalized();
      const Eigen::Vector3d on_plane = 0.5 * m.Apply(Eigen::Vector3d::Zero());
      auto side = [&](const std::vector<std::uint32_t>& points) {
        double sum = 0;
        for (std::uint32_t p : points) sum += n.dot(cloud.positions[p].cast<double>() - on_plane);
        return sum;
      };
      const bool swap = side(found.validated.urshape_points) * side(s.urshape_points) < 0;
      const PointLabels& labels = found.validated.point_instance;
      for (std::size_t e = 0; e < labels.labelled(); ++e) {
        const std::uint32_t p = labels.points()[e];
        const std::int32_t i = labels.labels()[e];
        const std::int32_t to = swap ? 1 - i : i;
        out.point_symmetry[p] = id;
        out.point_instance[p] = to;
        ++s.instance_points[static_cast<std::size_t>(to)];
        if (to == 0) s.urshape_points.push_back(static_cast<std::uint32_t>(p));
      }
      std::sort(s.urshape_points.begin(), s.urshape_points.end());
      s.urshape_voxels += found.validated.urshape_voxels;
      s.filled_voxels += found.validated.filled_voxels;
      s.score = SymmetryScore(s.urshape_voxels, 2, options.validation);
      ++s.merged_mirror_finds;
      spdlog::debug("detect: a mirror-search find of {} points joins symmetry {} (the same mirror; now {} points)",
                    CoveredPoints(found.validated), id, s.instance_points[0] + s.instance_points[1]);
    };
    auto keep_mirror = [&](const SymmetryCandidate& found) {
      const int target = merge_target(found);
      const int id = target >= 0 ? target : static_cast<int>(out.symmetries.size());
      AddRelations(found, id, centre, same_map, same_angle, out.relations, /*raise_support=*/false);
      if (target >= 0) {
        merge_mirror(found, target);
      } else {
        keep(found, RefinementStats{}, id, SymmetrySource::kMirror);
      }
      // A deferred global reflection found again here (a building's one mirror) is kept now.
      const RigidTransform& m = found.validated.instances[1];
      std::erase_if(deferred, [&](const SymmetryCandidate& g) {
        const RigidTransform& t = g.validated.instances.back();
        return g.validated.instances.size() == 2 && t.is_reflection() && t.RotationAngleTo(m) <= same_angle &&
               (t.Apply(centre) - m.Apply(centre)).norm() <= same_map;
      });
    };
    for (int round = 0, mirror_failed = 0; round < options.mirror.rounds && !mirrors.empty(); ++round) {
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<SeededTransforms> disjoint;
      SYMSCAN_ASSIGN_OR_RETURN(auto found, FindMirrorCandidate(*index, out.point_symmetry, features, mirrors, options.validation,
                                                               options.mirror, options.seed * kMirrorSeedFactor + static_cast<std::uint64_t>(round),
                                                               progress, options.mirror.keep_disjoint ? &disjoint : nullptr));
      out.validation_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const std::size_t covered = found ? CoveredPoints(found->validated) : 0;
      spdlog::debug("detect: mirror search {} ({} mirrors): best covers {} points{}", round, mirrors.size(), covered,
                    covered >= options.min_points ? " (kept)" : " (below min_points)");
      if (covered < options.min_points) {
        // Seeds are random: like the lattice search, only search_failed_rounds in a row end it.
        if (++mirror_failed >= options.search_failed_rounds) break;
        continue;
      }
      mirror_failed = 0;
      keep_mirror(*found);
      // The other candidates on disjoint points, validated again on the claims now.
      std::size_t extra = 0;
      for (const SeededTransforms& job : disjoint) {
        SymmetryCandidate c;
        c.lines.base0 = UINT32_MAX;
        c.reference = job.reference;
        SYMSCAN_ASSIGN_OR_RETURN(c.validated, ValidateSymmetry(*index, out.point_symmetry, job.reference, job.transforms,
                                                               features.epsilon_res, options.validation, progress));
        if (c.validated.instances.size() < 2 || CoveredPoints(c.validated) < options.min_points) continue;
        keep_mirror(c);
        ++extra;
      }
      if (!disjoint.empty()) spdlog::debug("detect: mirror search {}: {} of {} disjoint runners-up kept", round, extra, disjoint.size());
    }
  }
  // Deferred global symmetries, on what the decomposition left unclaimed.
  for (SymmetryCandidate& g : deferred) {
    std::vector<RigidTransform> transforms(g.validated.instances.begin() + 1, g.validated.instances.end());
    SYMSCAN_ASSIGN_OR_RETURN(g.validated, ValidateSymmetry(*index, out.point_symmetry, g.reference, transforms,
                                                           features.epsilon_res, options.validation, progress));
    const std::size_t covered = CoveredPoints(g.validated);
    if (covered < options.min_points) continue;
    const int id = static_cast<int>(out.symmetries.size());
    spdlog::debug("detect: a deferred 2-instance symmetry covers {} unclaimed points: kept as symmetry {}", covered, id);
    AddRelations(g, id, centre, same_map, same_angle, out.relations);  // its relation now points at it
    keep(g, RefinementStats{}, id, SymmetrySource::kDeferredGlobal);
  }
  // Completion: every symmetry's urshape under the maps between instances, on what is left.
  {
    const std::vector<RigidTransform> maps = completion_maps();
    for (std::size_t id = 0; id < out.symmetries.size(); ++id) SYMSCAN_RETURN_IF_ERROR(complete(id, maps));
  }
  // The bands a voxel wide where instances stop short of their mirror image or a neighbour.
  {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<GapClosingSymmetry> view;
    for (auto& d : out.symmetries) view.push_back({&d.instances, &d.instance_points, &d.urshape_points});
    SYMSCAN_ASSIGN_OR_RETURN(out.gap_closing, CloseInstanceGaps(cloud, options.validation.voxel_size_res * features.epsilon_res,
                                                                features.epsilon_res, options.gap_closing, view, out.point_symmetry,
                                                                out.point_instance, progress));
    out.gap_closing_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    spdlog::debug("detect: gap closing: {} of {} unclaimed points beside an instance joined it", out.gap_closing.added,
                  out.gap_closing.candidates);
  }
  // Most important first (refinement can reorder scores found round by round).
  std::vector<int> order(out.symmetries.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return out.symmetries[a].score > out.symmetries[b].score; });
  std::vector<int> new_id(order.size());
  std::vector<DetectedSymmetry> sorted;
  for (std::size_t k = 0; k < order.size(); ++k) {
    new_id[static_cast<std::size_t>(order[k])] = static_cast<int>(k);
    sorted.push_back(std::move(out.symmetries[static_cast<std::size_t>(order[k])]));
  }
  out.symmetries = std::move(sorted);
  for (auto& s : out.point_symmetry)
    if (s >= 0) s = new_id[static_cast<std::size_t>(s)];
  for (auto& r : out.relations)
    if (r.symmetry >= 0) r.symmetry = new_id[static_cast<std::size_t>(r.symmetry)];
  std::stable_sort(out.relations.begin(), out.relations.end(),
                   [](const SymmetryRelation& a, const SymmetryRelation& b) { return a.support > b.support; });
  return out;
}

}  // namespace symscan
