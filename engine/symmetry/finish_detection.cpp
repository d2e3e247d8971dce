// DetectSymmetries' last stages: deferred global symmetries on what the decomposition left,
// completion of every symmetry, gap closing, and the final order.
#include <algorithm>

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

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

namespace {

// Drops symmetry `id`'s instances whose `keep` is false (instance 0 always stays), renumbering
// the rest in order.
void DropInstances(DetectionState& s, std::size_t id, const std::vector<char>& keep,
                   const std::vector<std::vector<std::uint32_t>>& points) {
  DetectedSymmetry& d = s.out.symmetries[id];
  const std::size_t n = d.instances.size();
  const std::size_t first_completed = n - std::min(n, d.added_by_completion);
  std::vector<RigidTransform> instances;
  std::vector<std::size_t> counts;
  for (std::size_t i = 0; i < n; ++i) {
    if (!keep[i]) {
      for (std::uint32_t p : points[i]) s.out.point_symmetry[p] = -1, s.out.point_instance[p] = -1;
      if (i >= first_completed) --d.added_by_completion;
      continue;
    }
    const std::int32_t to = static_cast<std::int32_t>(instances.size());
    for (std::uint32_t p : points[i]) s.out.point_instance[p] = to;
    instances.push_back(d.instances[i]);
    counts.push_back(d.instance_points[i]);
  }
  d.instances = std::move(instances);
  d.instance_points = std::move(counts);
  d.score = SymmetryScore(d.urshape_voxels, d.instances.size(), s.options.validation);
}

// Removes the symmetries left with fewer than two instances (their points become free).
void RemoveLoneSymmetries(DetectionState& s) {
  SymmetryDetection& out = s.out;
  if (std::all_of(out.symmetries.begin(), out.symmetries.end(), [](const DetectedSymmetry& d) { return d.instances.size() >= 2; }))
    return;
  std::vector<int> new_id(out.symmetries.size(), -1);
  std::vector<DetectedSymmetry> kept;
  for (std::size_t id = 0; id < out.symmetries.size(); ++id) {
    if (out.symmetries[id].instances.size() < 2) continue;
    new_id[id] = static_cast<int>(kept.size());
    kept.push_back(std::move(out.symmetries[id]));
  }
  out.symmetries = std::move(kept);
  for (std::size_t p = 0; p < out.point_symmetry.size(); ++p) {
    std::int32_t& id = out.point_symmetry[p];
    if (id < 0) continue;
    id = new_id[static_cast<std::size_t>(id)];
    if (id < 0) out.point_instance[p] = -1;
  }
  for (auto& r : out.relations)
    if (r.symmetry >= 0) r.symmetry = new_id[static_cast<std::size_t>(r.symmetry)];
}

}  // namespace

Status VerifyAllInstances(DetectionState& s) {
  const InstanceVerificationOptions& o = s.options.verification;
  if (!o.enabled || s.out.symmetries.empty()) return Status::Ok();
  SymmetryDetection& out = s.out;
  // Each symmetry's points, per instance.
  std::vector<std::vector<std::vector<std::uint32_t>>> points(out.symmetries.size());
  for (std::size_t id = 0; id < out.symmetries.size(); ++id) points[id].resize(out.symmetries[id].instances.size());
  for (std::size_t p = 0; p < out.point_symmetry.size(); ++p) {
    const std::int32_t id = out.point_symmetry[p], i = out.point_instance[p];
    if (id >= 0 && i >= 0) points[static_cast<std::size_t>(id)][static_cast<std::size_t>(i)].push_back(static_cast<std::uint32_t>(p));
  }
  const double tol = o.tolerance_res * s.features.epsilon_res + 3.0 * std::max(0.0, s.options.validation.noise);
  std::vector<std::vector<char>> keep(out.symmetries.size());
  tbb::parallel_for(std::size_t{0}, out.symmetries.size(), [&](std::size_t id) {
    const DetectedSymmetry& d = out.symmetries[id];
    keep[id].assign(d.instances.size(), 1);
    // Patches of wall or plate: the urshape, or an instance where the urshape is not one.
    const bool by_support = !s.on_support.empty() && o.max_support_share < 1;
    auto mostly_support = [&](const std::vector<std::uint32_t>& pts) {
      const auto on = std::count_if(pts.begin(), pts.end(), [&](std::uint32_t p) { return s.on_support[p] != 0; });
      return static_cast<double>(on) > o.max_support_share * static_cast<double>(pts.size());
    };
    if (by_support && !d.urshape_points.empty() && mostly_support(d.urshape_points)) {
      std::fill(keep[id].begin() + 1, keep[id].end(), 0);
      return;
    }
    for (std::size_t i = 1; i < d.instances.size() && by_support; ++i)
      if (!points[id][i].empty() && mostly_support(points[id][i])) keep[id][i] = 0;
    for (std::size_t i = 1; i < d.instances.size(); ++i)
      if (keep[id][i])
        keep[id][i] = LandingShare(s.cloud, s.tree, points[id][i], d.instances[0] * d.instances[i].Inverse(), tol, o.samples) >=
                      o.min_landing;
  });
  for (std::size_t id = 0; id < out.symmetries.size(); ++id) {
    const std::size_t dropped = static_cast<std::size_t>(std::count(keep[id].begin(), keep[id].end(), 0));
    if (dropped == 0) continue;
    out.funnel.unverified_instances += dropped;
    spdlog::debug("detect: verification drops {} of symmetry {}'s {} instances ({})", dropped, id,
                  out.symmetries[id].instances.size(), SymmetrySourceName(out.symmetries[id].found_by));
    DropInstances(s, id, keep[id], points[id]);
    if (out.symmetries[id].instances.size() < 2) ++out.funnel.unverified_symmetries;
  }
  RemoveLoneSymmetries(s);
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
