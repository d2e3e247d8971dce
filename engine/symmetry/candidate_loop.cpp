#include "engine/symmetry/candidate_loop.h"

#include <algorithm>
#include <chrono>
#include <mutex>
#include <cmath>
#include <optional>

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

namespace symscan {

Status CandidateLoopOptions::Validate() const {
  SYMSCAN_RETURN_IF_ERROR(CheckRange("candidates", candidates, 1, 1000));
  if (!(min_instance_fraction >= 0 && min_instance_fraction < 1)) return InvalidArgumentError("CandidateLoopOptions.min_instance_fraction must be in [0, 1)");
  if (!(max_block_fraction >= 0 && max_block_fraction <= 1)) return InvalidArgumentError("CandidateLoopOptions.max_block_fraction must be in [0, 1]");
  if (!(disjoint_min_score_fraction >= 0 && disjoint_min_score_fraction <= 1)) return InvalidArgumentError("CandidateLoopOptions.disjoint_min_score_fraction must be in [0, 1]");
  if (!(min_growth_gain >= 1) || !std::isfinite(min_growth_gain)) return InvalidArgumentError("CandidateLoopOptions.min_growth_gain must be >= 1");
  return Status::Ok();
}

bool RanksAbove(const ValidatedSymmetry& a, const ValidatedSymmetry& b, std::size_t min_points) {
  const bool a_covers = CoveredPoints(a) >= min_points, b_covers = CoveredPoints(b) >= min_points;
  if (a_covers != b_covers) return a_covers;
  return a.score > b.score;
}

StatusOr<ValidatedSymmetry> ValidateDroppingWeakInstances(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                                          const Eigen::Vector3d& reference, const std::vector<RigidTransform>& transforms,
                                                          double epsilon_res, const ValidationOptions& validation, double fraction,
                                                          Progress& progress) {
  SYMSCAN_ASSIGN_OR_RETURN(auto v, ValidateSymmetry(index, claimed, reference, transforms, epsilon_res, validation, progress));
  const double floor = fraction * static_cast<double>(v.instance_points[0]);
  std::vector<RigidTransform> kept;
  for (std::size_t i = 1; i < v.instances.size(); ++i)
    if (static_cast<double>(v.instance_points[i]) >= floor) kept.push_back(v.instances[i]);
  if (kept.empty() || kept.size() + 1 == v.instances.size()) return v;
  return ValidateSymmetry(index, claimed, reference, kept, epsilon_res, validation, progress);
}

StatusOr<SeededValidation> ValidateBestSeeded(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                              const std::vector<SeededTransforms>& jobs, double epsilon_res,
                                              const ValidationOptions& validation, double fraction, Progress& progress,
                                              bool keep_runners_up) {
  SeededValidation result;
  std::optional<SymmetryCandidate>& best = result.best;
  std::vector<SeededResult> ranked;
  std::size_t best_job = jobs.size();
  Status error = Status::Ok();
  std::mutex mu;
  tbb::parallel_for(std::size_t{0}, jobs.size(), [&](std::size_t j) {
    auto r = ValidateDroppingWeakInstances(index, claimed, jobs[j].reference, jobs[j].transforms, epsilon_res, validation,
                                           fraction, progress);
    SeededResult x{j, 0, {}};
    if (keep_runners_up && r.ok()) {
      x.score = r->score;
      x.points = r->point_instance.points();
    }
    std::lock_guard<std::mutex> lock(mu);
    if (!r.ok()) {
      if (r.status().code() == StatusCode::kCancelled) error = r.status();
      return;  // otherwise e.g. no instance claims enough points
    }
    if (r->instances.size() < 2 || r->urshape_voxels == 0) return;
    if (keep_runners_up) ranked.push_back(std::move(x));
    if (best && (r->score < best->validated.score || (r->score == best->validated.score && j > best_job))) return;
    SymmetryCandidate c;
    c.lines.base0 = UINT32_MAX;  // no base
    c.reference = jobs[j].reference;
    c.validated = std::move(r).value();
    best = std::move(c);
    best_job = j;
  });
  if (!error.ok()) return error;
  if (keep_runners_up) {
    std::sort(ranked.begin(), ranked.end(), [](const SeededResult& a, const SeededResult& b) {
      return a.score != b.score ? a.score > b.score : a.job < b.job;
    });
    if (!ranked.empty()) ranked.erase(ranked.begin());  // the best
    result.runners_up = std::move(ranked);
  }
  return result;
}

namespace {

// Positions into `in_order` of the point lists disjoint from `best`'s points and from every
// list taken before them (the lattice, mirror and outer-loop runners-up).
std::vector<std::size_t> TakeDisjoint(const PointLabels& best, const std::vector<const std::vector<std::uint32_t>*>& in_order) {
  std::vector<std::size_t> out;
  std::vector<char> taken(best.size(), 0);
  for (std::uint32_t p : best.points()) taken[p] = 1;
  for (std::size_t k = 0; k < in_order.size(); ++k) {
    const std::vector<std::uint32_t>& points = *in_order[k];
    if (std::any_of(points.begin(), points.end(), [&](std::uint32_t p) { return p >= taken.size() || taken[p] != 0; })) continue;
    for (std::uint32_t p : points) taken[p] = 1;
    out.push_back(k);
  }
  return out;
}

}  // namespace

std::vector<SeededTransforms> DisjointRunnersUp(const ValidatedSymmetry& best, const std::vector<SeededResult>& runners_up,
                                                const std::vector<SeededTransforms>& jobs) {
  std::vector<const std::vector<std::uint32_t>*> lists;
  for (const SeededResult& r : runners_up) lists.push_back(&r.points);
  std::vector<SeededTransforms> out;
  for (std::size_t k : TakeDisjoint(best.point_instance, lists)) out.push_back(jobs[runners_up[k].job]);
  return out;
}

std::vector<std::size_t> DisjointCandidates(const std::vector<SymmetryCandidate>& all, std::size_t best,
                                            std::size_t min_points) {
  std::vector<std::size_t> out;
  if (best >= all.size()) return out;
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (i != best && CoveredPoints(all[i].validated) >= min_points) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return RanksAbove(all[a].validated, all[b].validated, min_points);
  });
  std::vector<const std::vector<std::uint32_t>*> lists;
  for (std::size_t i : order) lists.push_back(&all[i].validated.point_instance.points());
  for (std::size_t k : TakeDisjoint(all[best].validated.point_instance, lists)) out.push_back(order[k]);
  return out;
}

StatusOr<SymmetryCandidate> ValidateLineCandidate(const ValidationIndex& index,
                                                  const std::vector<std::int32_t>& claimed, const LineFeatures& features,
                                                  const LineSymmetryCandidate& lines, const ValidationOptions& validation,
                                                  const CandidateLoopOptions& options, Progress& progress) {
  SymmetryCandidate out;
  out.lines = lines;
  out.reference = features.bases[lines.base0].corner.cast<double>();
  // Several matches may land on the same place (a corner and its own mirror image); keep the
  // best-scoring transform per target location.
  std::vector<const LineMatch*> order;
  for (const auto& m : lines.matches) order.push_back(&m);
  std::stable_sort(order.begin(), order.end(), [](const LineMatch* a, const LineMatch* b) { return a->score > b->score; });
  const double same_place = validation.voxel_size_res * features.epsilon_res;
  std::vector<RigidTransform> transforms;
  for (const LineMatch* m : order) {
    const Eigen::Vector3d target = m->transform.Apply(out.reference);
    if ((target - out.reference).norm() < same_place) continue;
    bool taken = false;
    for (const auto& t : transforms) taken = taken || (t.Apply(out.reference) - target).norm() < same_place;
    if (!taken) transforms.push_back(m->transform);
  }
  if (transforms.empty()) return FailedPreconditionError("ValidateLineCandidate: no transform left to validate");
  for (int pass = 0; pass < 2; ++pass) {
    SYMSCAN_ASSIGN_OR_RETURN(out.validated, ValidateSymmetry(index, claimed, out.reference, transforms,
                                                             features.epsilon_res, validation, progress));
    const double floor = options.min_instance_fraction * static_cast<double>(out.validated.instance_points[0]);
    std::vector<RigidTransform> kept;
    for (std::size_t i = 1; i < out.validated.instances.size(); ++i)
      if (static_cast<double>(out.validated.instance_points[i]) >= floor) kept.push_back(out.validated.instances[i]);
    if (kept.empty()) return FailedPreconditionError("ValidateLineCandidate: no instance claims enough points");
    if (kept.size() == transforms.size() || pass == 1) break;
    transforms = std::move(kept);
  }
  return out;
}

Status PruneBlockingInstances(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                              const LineFeatures& features, const ValidationOptions& validation,
                              const CandidateLoopOptions& options, SymmetryCandidate& candidate, Progress& progress) {
  const ValidatedSymmetry& v = candidate.validated;
  if (options.max_block_fraction >= 1 || v.mismatch_voxels < 8 || v.instances.size() <= 3) return Status::Ok();
  const double limit = options.max_block_fraction * static_cast<double>(v.mismatch_voxels);
  if (static_cast<double>(v.instance_blocks[0]) > limit) return Status::Ok();  // the urshape itself is the odd one
  std::vector<RigidTransform> kept;
  for (std::size_t i = 1; i < v.instances.size(); ++i)
    if (static_cast<double>(v.instance_blocks[i]) <= limit) kept.push_back(v.instances[i]);
  if (kept.size() < 2 || kept.size() + 1 == v.instances.size()) return Status::Ok();
  SYMSCAN_ASSIGN_OR_RETURN(auto pruned, ValidateSymmetry(index, claimed, candidate.reference, kept, features.epsilon_res,
                                                         validation, progress));
  if (static_cast<double>(pruned.urshape_voxels) < options.min_growth_gain * static_cast<double>(v.urshape_voxels)) return Status::Ok();
  spdlog::debug("candidate from base {}: {} blocking instances dropped, urshape {} -> {} voxels", candidate.lines.base0,
                v.instances.size() - 1 - kept.size(), v.urshape_voxels, pruned.urshape_voxels);
  candidate.validated = std::move(pruned);
  return Status::Ok();
}

StatusOr<CandidateLoopResult> RunCandidateLoop(const ValidationIndex& index,
                                               const std::vector<std::int32_t>& claimed, const LineFeatures& features,
                                               const std::vector<char>& usable_bases, const InnerLoopOptions& inner,
                                               const ValidationOptions& validation, const CandidateLoopOptions& options,
                                               std::uint64_t seed, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(inner.Validate());
  const LineMatcher matcher(features, inner);
  return RunCandidateLoop(index, claimed, matcher, usable_bases, validation, options, seed, progress);
}

StatusOr<CandidateLoopResult> RunCandidateLoop(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                               const LineMatcher& matcher, const std::vector<char>& usable_bases,
                                               const ValidationOptions& validation, const CandidateLoopOptions& options,
                                               std::uint64_t seed, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  const LineFeatures& features = matcher.features();
  CandidateLoopResult result;
  // Inner loops one after another (each runs its trials in parallel), then every candidate's
  // validation at once: candidates are independent, so the result does not depend on the
  // schedule.
  const auto n = static_cast<std::size_t>(options.candidates);
  std::vector<LineSymmetryCandidate> lines(n);
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t c = 0; c < n; ++c) {
    const std::uint64_t trials_seed = seed * 1000003ull + static_cast<std::uint64_t>(c) + 1;
    SYMSCAN_ASSIGN_OR_RETURN(lines[c], RunInnerLoop(matcher, trials_seed, usable_bases, progress));
  }
  const auto t1 = std::chrono::steady_clock::now();
  result.inner_loop_s = std::chrono::duration<double>(t1 - t0).count();
  // The inner loops often return one candidate several times (pre-emption keeps the best B0s of
  // the same usable set): each distinct one is validated once, its copies share the result.
  auto same = [](const LineSymmetryCandidate& a, const LineSymmetryCandidate& b) {
    if (a.base0 != b.base0 || a.score != b.score || a.matches.size() != b.matches.size()) return false;
    for (std::size_t m = 0; m < a.matches.size(); ++m)
      if (a.matches[m].base != b.matches[m].base || a.matches[m].transform.RowMajor() != b.matches[m].transform.RowMajor()) return false;
    return true;
  };
  std::vector<std::size_t> first(n);
  for (std::size_t c = 0; c < n; ++c) {
    first[c] = c;
    for (std::size_t e = 0; e < c && first[c] == c; ++e)
      if (first[e] == e && same(lines[c], lines[e])) first[c] = e;
  }
  std::vector<std::optional<StatusOr<SymmetryCandidate>>> validated(n);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t c) {
    if (lines[c].matches.empty() || first[c] != c) return;
    validated[c] = ValidateLineCandidate(index, claimed, features, lines[c], validation, options, progress);
  });
  for (std::size_t c = 0; c < n; ++c) {
    if (!lines[c].matches.empty()) ++result.line_candidates;
    if (first[c] != c) validated[c] = validated[first[c]];
    else if (validated[c]) ++result.validations;
  }
  std::size_t best_index = 0;
  for (std::size_t c = 0; c < n; ++c) {
    if (!validated[c]) continue;
    auto& cand = *validated[c];
    if (!cand.ok()) {
      if (cand.status().code() == StatusCode::kCancelled) return cand.status();
      spdlog::debug("candidate {} ({} line matches, score {:.1f}): {}", c, lines[c].matches.size(), lines[c].score, cand.status().ToString());
      result.failed_bases.push_back(lines[c].base0);
      for (const auto& m : lines[c].matches) result.failed_targets.push_back(m.base);
      continue;
    }
    if (cand->validated.instances.size() < 2 || cand->validated.urshape_voxels == 0) {
      const auto& v = cand->validated;
      spdlog::debug("candidate {} ({} line matches): {} instances, {} urshape voxels (rejected: {} mismatch, {} collision, "
                    "{} claimed, {} empty)", c, lines[c].matches.size(), v.instances.size(), v.urshape_voxels,
                    v.mismatch_voxels, v.collision_voxels, v.claimed_voxels, v.empty_voxels);
      if (first[c] == c && v.dropped_for_evidence > 0) ++result.evidence_rejected;
      result.failed_bases.push_back(lines[c].base0);
      for (const auto& m : lines[c].matches) result.failed_targets.push_back(m.base);
      continue;
    }
    {
      const auto& v = cand->validated;
      spdlog::debug("candidate {} from base {} ({} line matches): {} instances, {} urshape voxels ({} filled), score {:.0f}; "
                    "growth stopped at {} mismatch, {} collision, {} claimed, {} empty voxels",
                    c, lines[c].base0, lines[c].matches.size(), v.instances.size(), v.urshape_voxels, v.filled_voxels, v.score,
                    v.mismatch_voxels, v.collision_voxels, v.claimed_voxels, v.empty_voxels);
    }
    if (!result.best || RanksAbove(cand->validated, result.best->validated, options.min_points)) {
      result.best = *cand;
      best_index = result.all.size();
    }
    result.all.push_back(std::move(cand).value());
  }
  if (options.keep_disjoint && result.best) result.disjoint = DisjointCandidates(result.all, best_index, options.min_points);
  // Only the winner is pruned (one more validation per round, not one per candidate).
  if (result.best) SYMSCAN_RETURN_IF_ERROR(PruneBlockingInstances(index, claimed, features, validation, options, *result.best, progress));
  result.validation_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  return result;
}

}  // namespace symscan
