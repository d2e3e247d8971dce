// The outer loop of DetectSymmetries (thesis 4.5): candidate loop, refinement and keeping,
// round by round, on what is still unclaimed.
#include <algorithm>

#include <spdlog/spdlog.h>

#include "engine/symmetry/detection_state.h"

namespace symscan {

namespace {

std::size_t CountUsable(const std::vector<char>& usable) {
  return static_cast<std::size_t>(std::count(usable.begin(), usable.end(), 1));
}

// The round's other candidates on disjoint points (CandidateLoopOptions::keep_disjoint), each
// validated again on the claims now and refined as the winner was.
Status KeepDisjointRunnersUp(DetectionState& s, const CandidateLoopResult& loop, const SymmetryCandidate& best,
                             std::uint64_t seed, int round) {
  const SymmetryDetectionOptions& o = s.options;
  std::size_t extra = 0;
  for (std::size_t k = 0; k < loop.disjoint.size(); ++k) {
    const SymmetryCandidate& runner_up = loop.all[loop.disjoint[k]];
    const auto t_again = std::chrono::steady_clock::now();
    auto again = ValidateLineCandidate(*s.index, s.out.point_symmetry, s.features, runner_up.lines, o.validation, s.candidates,
                                       s.progress);
    s.out.validation_s += SecondsSince(t_again);
    if (!again.ok()) {
      if (again.status().code() == StatusCode::kCancelled) return again.status();
      continue;  // e.g. no instance claims enough points any more
    }
    SymmetryCandidate c = std::move(again).value();
    if (c.validated.instances.size() < 2 || CoveredPoints(c.validated) < o.min_points) continue;
    const auto t_prune = std::chrono::steady_clock::now();
    SYMSCAN_RETURN_IF_ERROR(PruneBlockingInstances(*s.index, s.out.point_symmetry, s.features, o.validation, s.candidates, c,
                                                   s.progress));
    s.out.validation_s += SecondsSince(t_prune);
    const auto t_refine = std::chrono::steady_clock::now();
    SYMSCAN_ASSIGN_OR_RETURN(auto st, RefineSymmetry(*s.index, s.out.point_symmetry, s.features, s.matcher, s.usable, o.inner,
                                                     o.validation, s.refinement, seed + 1 + k, c, s.progress, s.TopSteps()));
    s.out.refinement_s += SecondsSince(t_refine);
    const std::size_t covered = CoveredPoints(c.validated);
    const bool global = s.IsGlobal(c.validated);
    const bool weak = c.validated.score < s.candidates.disjoint_min_score_fraction * best.validated.score;
    const bool left = covered < o.min_points || global || weak;
    spdlog::debug("detect: round {}: disjoint runner-up from base {}: {} instances covering {} points, score {:.3g} "
                  "(the winner's {:.3g}){}", round, c.lines.base0, c.validated.instances.size(), covered,
                  c.validated.score, best.validated.score, left ? " (left for a later round)" : " (kept)");
    if (left) continue;  // a later round may find it again
    const int cid = static_cast<int>(s.out.symmetries.size());
    s.AddRelations(c, cid);
    SYMSCAN_RETURN_IF_ERROR(s.Record(c, st, cid, SymmetrySource::kOuterRunnerUp));
    s.usable[c.lines.base0] = 0;
    ++extra;
  }
  if (!loop.disjoint.empty())
    spdlog::debug("detect: round {}: {} of {} disjoint runners-up kept", round, extra, loop.disjoint.size());
  return Status::Ok();
}

enum class RoundOutcome { kKept, kFailed };

// One outer round: the candidate loop, refinement of its winner, and keeping it (with the
// round's disjoint runners-up) when it covers min_points and is not a deferred global symmetry.
StatusOr<RoundOutcome> RunOuterRound(DetectionState& s, int round) {
  const SymmetryDetectionOptions& o = s.options;
  SymmetryDetection& out = s.out;
  const std::uint64_t seed = o.seed * kRoundSeedFactor + static_cast<std::uint64_t>(round);
  SYMSCAN_ASSIGN_OR_RETURN(auto loop, RunCandidateLoop(*s.index, out.point_symmetry, s.matcher, s.usable, o.validation,
                                                       s.candidates, seed, s.progress));
  out.inner_loop_s += loop.inner_loop_s;
  out.validation_s += loop.validation_s;
  out.funnel.line_candidates += loop.line_candidates;
  out.funnel.validations += loop.validations;
  out.funnel.grew += loop.all.size();
  out.funnel.evidence_rejected += loop.evidence_rejected;
  for (std::uint32_t b : loop.failed_targets)
    if (s.usable[b] == 1) s.usable[b] = 2;  // a target, never drawn as B0
  for (std::uint32_t b : loop.failed_bases) s.usable[b] = 0;
  if (!loop.best) {
    // No validated candidate this round: another round samples other bases and trials.
    spdlog::debug("detect: round {}: no validated candidate ({} usable bases, {} candidates validated)", round,
                  CountUsable(s.usable), loop.all.size());
    return RoundOutcome::kFailed;
  }
  SymmetryCandidate best = *loop.best;
  const auto t_refine = std::chrono::steady_clock::now();
  SYMSCAN_ASSIGN_OR_RETURN(auto stats, RefineSymmetry(*s.index, out.point_symmetry, s.features, s.matcher, s.usable, o.inner,
                                                      o.validation, s.refinement, seed, best, s.progress, s.TopSteps()));
  const double refine_s = SecondsSince(t_refine);
  out.refinement_s += refine_s;
  const std::size_t covered = CoveredPoints(best.validated);
  const bool global = s.IsGlobal(best.validated);
  const int id = covered >= o.min_points && !global ? static_cast<int>(out.symmetries.size()) : -1;
  out.funnel.largest_cover = std::max(out.funnel.largest_cover, covered);
  if (id < 0 && !global) ++out.funnel.below_min_points;
  if (global) {
    ++out.funnel.deferred_global;
    spdlog::debug("detect: round {}: a 2-instance symmetry covering {} of {} points is kept as a relation only", round, covered,
                  s.cloud.size());
    s.deferred.push_back(best);
  }
  spdlog::debug("detect: round {}: best of {} candidates has {} instances covering {} points ({}), urshape {} voxels "
                "({} filled), {} added by refinement; inner loops {:.2f} s, validation {:.2f} s, refinement {:.2f} s",
                round, loop.all.size(), best.validated.instances.size(), covered,
                id >= 0 ? "kept" : (global ? "deferred as global" : "below min_points"), best.validated.urshape_voxels,
                best.validated.filled_voxels, stats.added_by_bases + stats.added_by_prediction + stats.added_by_lattice,
                loop.inner_loop_s, loop.validation_s, refine_s);
  for (const auto& c : loop.all) s.AddRelations(c, -1);
  s.AddRelations(best, id);
  if (id < 0) {
    // The failed candidate's bases are visited so the next round samples elsewhere.
    s.usable[best.lines.base0] = 0;
    for (const auto& m : best.lines.matches) s.usable[m.base] = 0;
    return RoundOutcome::kFailed;
  }
  SYMSCAN_RETURN_IF_ERROR(s.Record(best, stats, id, SymmetrySource::kOuterLoop));
  SYMSCAN_RETURN_IF_ERROR(KeepDisjointRunnersUp(s, loop, best, seed, round));
  s.VisitClaimedBases();
  s.usable[best.lines.base0] = 0;
  return RoundOutcome::kKept;
}

}  // namespace

Status RunOuterLoop(DetectionState& s) {
  int failed_rounds = 0;
  for (int round = 0; round < s.options.max_outer; ++round) {
    s.out.outer_rounds = round + 1;
    if (CountUsable(s.usable) < 2) break;
    SYMSCAN_ASSIGN_OR_RETURN(const RoundOutcome outcome, RunOuterRound(s, round));
    if (outcome == RoundOutcome::kFailed) {
      // One RanSaC round can be unlucky: only max_failed_rounds in a row end the loop.
      if (++failed_rounds >= s.options.max_failed_rounds) break;
      continue;
    }
    failed_rounds = 0;
    if (s.progress.was_interrupted()) return CancelledError("DetectSymmetries: cancelled");
  }
  return Status::Ok();
}

}  // namespace symscan
