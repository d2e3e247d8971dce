// DetectSymmetries' last stages: deferred global symmetries on what the decomposition left,
// completion of every symmetry, gap closing, and the final order.
#include <algorithm>

#include <spdlog/spdlog.h>

#include "engine/symmetry/detection_state.h"

namespace symscan {

Status KeepDeferredGlobals(DetectionState& s) {
  for (SymmetryCandidate& g : s.deferred) {
    std::vector<RigidTransform> transforms(g.validated.instances.begin() + 1, g.validated.instances.end());
    SYMSCAN_ASSIGN_OR_RETURN(g.validated, ValidateSymmetry(*s.index, s.out.point_symmetry, g.reference, transforms,
                                                           s.features.epsilon_res, s.options.validation, s.progress));
    const std::size_t covered = CoveredPoints(g.validated);
    if (covered < s.options.min_points) continue;
    const int id = static_cast<int>(s.out.symmetries.size());
    spdlog::debug("detect: a deferred 2-instance symmetry covers {} unclaimed points: kept as symmetry {}", covered, id);
    s.AddRelations(g, id);  // its relation now points at it
    s.Keep(g, RefinementStats{}, id, SymmetrySource::kDeferredGlobal);
  }
  return Status::Ok();
}

Status CompleteAllSymmetries(DetectionState& s) {
  const std::vector<RigidTransform> maps = s.CompletionMapsNow();
  for (std::size_t id = 0; id < s.out.symmetries.size(); ++id) SYMSCAN_RETURN_IF_ERROR(s.Complete(id, maps));
  return Status::Ok();
}

Status CloseAllInstanceGaps(DetectionState& s) {
  SymmetryDetection& out = s.out;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<GapClosingSymmetry> view;
  for (const auto& d : out.symmetries) view.push_back({&d.instances, &d.urshape_points});
  SYMSCAN_ASSIGN_OR_RETURN(const GapClosingResult closed,
                           CloseInstanceGaps(s.cloud, s.voxel, s.features.epsilon_res, s.options.gap_closing, view,
                                             out.point_symmetry, out.point_instance, s.progress));
  for (const GapJoin& j : closed.joins) {
    DetectedSymmetry& d = out.symmetries[static_cast<std::size_t>(j.symmetry)];
    out.point_symmetry[j.point] = j.symmetry;
    out.point_instance[j.point] = j.instance;
    ++d.instance_points[static_cast<std::size_t>(j.instance)];
    if (j.instance == 0) d.urshape_points.push_back(j.point);
  }
  for (auto& d : out.symmetries) std::sort(d.urshape_points.begin(), d.urshape_points.end());
  out.gap_closing = closed.stats;
  out.gap_closing_s = SecondsSince(t0);
  spdlog::debug("detect: gap closing: {} of {} unclaimed points beside an instance joined it", out.gap_closing.added,
                out.gap_closing.candidates);
  return Status::Ok();
}

void OrderByImportance(SymmetryDetection& out) {
  // Refinement and completion can reorder the scores found round by round.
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
  for (auto& id : out.point_symmetry)
    if (id >= 0) id = new_id[static_cast<std::size_t>(id)];
  for (auto& r : out.relations)
    if (r.symmetry >= 0) r.symmetry = new_id[static_cast<std::size_t>(r.symmetry)];
  std::stable_sort(out.relations.begin(), out.relations.end(),
                   [](const SymmetryRelation& a, const SymmetryRelation& b) { return a.support > b.support; });
}

}  // namespace symscan
