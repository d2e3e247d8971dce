// DetectSymmetries' lattice stage (beyond the thesis): element types without bases, placed
// under the steps of the symmetries found (FindLatticeCandidate, lattice_search.h).
#include <spdlog/spdlog.h>

#include "engine/symmetry/detection_state.h"

namespace symscan {

namespace {

Status KeepLatticeFind(DetectionState& s, const SymmetryCandidate& c, SymmetrySource source) {
  const int id = static_cast<int>(s.out.symmetries.size());
  s.AddRelations(c, id);
  return s.Record(c, RefinementStats{}, id, source);
}

// The round's other candidates on disjoint points, validated again on the claims now.
Status KeepLatticeRunnersUp(DetectionState& s, const std::vector<SeededTransforms>& disjoint, int round) {
  std::size_t extra = 0;
  for (const SeededTransforms& job : disjoint) {
    const auto t1 = std::chrono::steady_clock::now();
    SYMSCAN_ASSIGN_OR_RETURN(auto c, ValidateLatticeJob(*s.index, s.out.point_symmetry, s.features, job, s.options.validation,
                                                        s.options.lattice, s.progress));
    s.out.validation_s += SecondsSince(t1);
    if (!c || CoveredPoints(c->validated) < s.options.min_points) continue;
    SYMSCAN_RETURN_IF_ERROR(KeepLatticeFind(s, *c, SymmetrySource::kLatticeRunnerUp));
    ++extra;
  }
  if (!disjoint.empty()) spdlog::debug("detect: lattice search {}: {} of {} disjoint runners-up kept", round, extra, disjoint.size());
  return Status::Ok();
}

}  // namespace

Status RunLatticeStage(DetectionState& s) {
  const SymmetryDetectionOptions& o = s.options;
  for (int round = 0, failed = 0; round < o.lattice.rounds && !s.lattice.empty(); ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::uint64_t seed = o.seed * kRoundSeedFactor + kLatticeSalt + static_cast<std::uint64_t>(round);
    SYMSCAN_ASSIGN_OR_RETURN(SearchFind find, FindLatticeCandidate(*s.index, s.out.point_symmetry, s.features, s.TopSteps(),
                                                                   o.validation, o.lattice, seed, s.progress));
    s.out.validation_s += SecondsSince(t0);
    const std::optional<SymmetryCandidate>& found = find.best;
    const std::size_t covered = found ? CoveredPoints(found->validated) : 0;
    spdlog::debug("detect: lattice search {}: {} instances covering {} points{}", round,
                  found ? found->validated.instances.size() : 0, covered,
                  covered >= o.min_points ? " (kept)" : " (below min_points)");
    if (covered < o.min_points) {
      // Seeds are random: like the outer loop, only search_failed_rounds in a row end the search.
      if (++failed >= o.search_failed_rounds) break;
      continue;
    }
    failed = 0;
    SYMSCAN_RETURN_IF_ERROR(KeepLatticeFind(s, *found, SymmetrySource::kLattice));
    SYMSCAN_RETURN_IF_ERROR(KeepLatticeRunnersUp(s, find.disjoint, round));
  }
  return Status::Ok();
}

}  // namespace symscan
