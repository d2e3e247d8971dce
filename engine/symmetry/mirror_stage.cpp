// DetectSymmetries' mirror stage (beyond the thesis): unique self-symmetric elements (a door)
// under the verified reflections, on what is still unclaimed (FindMirrorCandidate,
// mirror_search.h). A find under the mirror of a kept 2-instance reflection that it touches
// joins that symmetry instead of becoming one of its own.
#include <algorithm>

#include <spdlog/spdlog.h>

#include "engine/symmetry/detection_state.h"

namespace symscan {

namespace {

bool SameMap(const DetectionState& s, const RigidTransform& a, const RigidTransform& b) {
  return a.RotationAngleTo(b) <= s.same_angle && (a.Apply(s.centre) - b.Apply(s.centre)).norm() <= s.same_map;
}

// The share of the find's points within a validation voxel of symmetry `id`'s points.
double Contact(const DetectionState& s, const SymmetryCandidate& found, std::size_t id) {
  const float reach = static_cast<float>(s.voxel);
  std::vector<Neighbor> nb;
  std::size_t touching = 0;
  for (std::uint32_t p : found.validated.point_instance.points()) {
    s.tree.Radius(s.cloud.positions[p], reach, nb);
    touching += std::any_of(nb.begin(), nb.end(), [&](const Neighbor& x) {
      return s.out.point_symmetry[x.first] == static_cast<std::int32_t>(id);
    });
  }
  return static_cast<double>(touching) / static_cast<double>(std::max<std::size_t>(1, CoveredPoints(found.validated)));
}

// The kept 2-instance reflection about the same plane as the find's that covers more than
// 1 / merge_fraction x its points and that it touches (merge_min_contact of its points within a
// validation voxel of that symmetry's), or -1. Other elements under the same plane (a facade's
// windows mirrored about its middle) stay symmetries of their own.
int MergeTarget(const DetectionState& s, const SymmetryCandidate& found) {
  const MirrorSearchOptions& o = s.options.mirror;
  const RigidTransform& m = found.validated.instances[1];
  if (o.merge_fraction <= 0 || !m.is_reflection()) return -1;
  const std::size_t covered = CoveredPoints(found.validated);
  for (std::size_t id = 0; id < s.out.symmetries.size(); ++id) {
    const DetectedSymmetry& d = s.out.symmetries[id];
    if (d.instances.size() != 2 || !d.instances[1].is_reflection()) continue;
    if (!SameMap(s, d.instances[1], m)) continue;  // instance 0 is the identity
    const double own = static_cast<double>(d.instance_points[0] + d.instance_points[1]);
    if (static_cast<double>(covered) >= o.merge_fraction * own) continue;
    const double contact = Contact(s, found, id);
    spdlog::debug("detect: a mirror-search find of {} points under symmetry {}'s mirror touches it with {:.2f} of its points",
                  covered, id, contact);
    if (contact >= o.merge_min_contact) return static_cast<int>(id);
  }
  return -1;
}

// The find's points join symmetry `id`'s instances: those on the side of the plane where its
// urshape lies go to instance 0.
void MergeMirror(DetectionState& s, const SymmetryCandidate& found, int id) {
  DetectedSymmetry& d = s.out.symmetries[static_cast<std::size_t>(id)];
  const RigidTransform& m = d.instances[1];
  // m(x) = R x + t with R = I - 2 n n^T; 0 and m(0) = t are mirror images, so t / 2 is on the plane.
  const Eigen::Matrix3d nn = 0.5 * (Eigen::Matrix3d::Identity() - m.linear());
  Eigen::Index col = 0;
  nn.colwise().norm().maxCoeff(&col);
  const Eigen::Vector3d n = nn.col(col).normalized();
  const Eigen::Vector3d on_plane = 0.5 * m.Apply(Eigen::Vector3d::Zero());
  auto side = [&](const std::vector<std::uint32_t>& points) {
    double sum = 0;
    for (std::uint32_t p : points) sum += n.dot(s.cloud.positions[p].cast<double>() - on_plane);
    return sum;
  };
  const bool swap = side(found.validated.urshape_points) * side(d.urshape_points) < 0;
  const PointLabels& labels = found.validated.point_instance;
  for (std::size_t e = 0; e < labels.labelled(); ++e) {
    const std::uint32_t p = labels.points()[e];
    const std::int32_t i = labels.labels()[e];
    const std::int32_t to = swap ? 1 - i : i;
    s.out.point_symmetry[p] = id;
    s.out.point_instance[p] = to;
    ++d.instance_points[static_cast<std::size_t>(to)];
    if (to == 0) d.urshape_points.push_back(p);
  }
  std::sort(d.urshape_points.begin(), d.urshape_points.end());
  d.urshape_voxels += found.validated.urshape_voxels;
  d.filled_voxels += found.validated.filled_voxels;
  d.score = SymmetryScore(d.urshape_voxels, 2, s.options.validation);
  ++d.merged_mirror_finds;
  spdlog::debug("detect: a mirror-search find of {} points joins symmetry {} (the same mirror; now {} points)",
                CoveredPoints(found.validated), id, d.instance_points[0] + d.instance_points[1]);
}

void KeepMirrorFind(DetectionState& s, const SymmetryCandidate& found) {
  const int target = MergeTarget(s, found);
  const int id = target >= 0 ? target : static_cast<int>(s.out.symmetries.size());
  s.AddRelations(found, id, /*raise_support=*/false);
  if (target >= 0) {
    MergeMirror(s, found, target);
  } else {
    s.Keep(found, RefinementStats{}, id, SymmetrySource::kMirror);
  }
  // A deferred global reflection found again here (a building's one mirror) is kept now.
  const RigidTransform& m = found.validated.instances[1];
  std::erase_if(s.deferred, [&](const SymmetryCandidate& g) {
    const RigidTransform& t = g.validated.instances.back();
    return g.validated.instances.size() == 2 && t.is_reflection() && SameMap(s, t, m);
  });
}

// The round's other candidates on disjoint points, validated again on the claims now.
Status KeepMirrorRunnersUp(DetectionState& s, const std::vector<SeededTransforms>& disjoint, int round) {
  std::size_t extra = 0;
  for (const SeededTransforms& job : disjoint) {
    SymmetryCandidate c;
    c.lines.base0 = UINT32_MAX;
    c.reference = job.reference;
    SYMSCAN_ASSIGN_OR_RETURN(c.validated, ValidateSymmetry(*s.index, s.out.point_symmetry, job.reference, job.transforms,
                                                           s.features.epsilon_res, s.options.validation, s.progress));
    if (c.validated.instances.size() < 2 || CoveredPoints(c.validated) < s.options.min_points) continue;
    KeepMirrorFind(s, c);
    ++extra;
  }
  if (!disjoint.empty()) spdlog::debug("detect: mirror search {}: {} of {} disjoint runners-up kept", round, extra, disjoint.size());
  return Status::Ok();
}

}  // namespace

Status RunMirrorStage(DetectionState& s) {
  const SymmetryDetectionOptions& o = s.options;
  std::vector<std::pair<RigidTransform, double>> verified;
  for (const auto& r : s.out.relations) verified.emplace_back(r.transform, r.support);
  const std::vector<RigidTransform> mirrors = VerifiedMirrors(verified, o.mirror);
  for (int round = 0, failed = 0; round < o.mirror.rounds && !mirrors.empty(); ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::uint64_t seed = o.seed * kMirrorSeedFactor + static_cast<std::uint64_t>(round);
    SYMSCAN_ASSIGN_OR_RETURN(SearchFind find, FindMirrorCandidate(*s.index, s.out.point_symmetry, s.features, mirrors,
                                                                  o.validation, o.mirror, seed, s.progress));
    const std::optional<SymmetryCandidate>& found = find.best;
    s.out.validation_s += SecondsSince(t0);
    const std::size_t covered = found ? CoveredPoints(found->validated) : 0;
    spdlog::debug("detect: mirror search {} ({} mirrors): best covers {} points{}", round, mirrors.size(), covered,
                  covered >= o.min_points ? " (kept)" : " (below min_points)");
    if (covered < o.min_points) {
      // Seeds are random: like the lattice search, only search_failed_rounds in a row end it.
      if (++failed >= o.search_failed_rounds) break;
      continue;
    }
    failed = 0;
    KeepMirrorFind(s, *found);
    SYMSCAN_RETURN_IF_ERROR(KeepMirrorRunnersUp(s, find.disjoint, round));
  }
  return Status::Ok();
}

}  // namespace symscan
