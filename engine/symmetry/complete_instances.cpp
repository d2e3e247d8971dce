#include "engine/symmetry/complete_instances.h"

#include <algorithm>
#include <cmath>

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include "engine/spatial/sparse_voxel_grid.h"
#include "engine/symmetry/align_on_scan.h"

namespace symscan {

Status CompletionOptions::Validate() const {
  if (!(min_support > 0 && min_support <= 1)) return InvalidArgumentError("CompletionOptions.min_support must be in (0, 1]");
  if (!(same_turn_deg > 0 && same_turn_deg <= 45)) return InvalidArgumentError("CompletionOptions.same_turn_deg must be in (0, 45]");
  if (!(max_claimed >= 0 && max_claimed <= 1)) return InvalidArgumentError("CompletionOptions.max_claimed must be in [0, 1]");
  if (!(min_instance_fraction >= 0 && min_instance_fraction < 1)) return InvalidArgumentError("CompletionOptions.min_instance_fraction must be in [0, 1)");
  if (!(coarse_alignment >= 1)) return InvalidArgumentError("CompletionOptions.coarse_alignment must be >= 1");
  if (scan_alignment_iterations < 0) return InvalidArgumentError("CompletionOptions.scan_alignment_iterations must be >= 0");
  if (!(screen_relax > 0 && screen_relax <= 1)) return InvalidArgumentError("CompletionOptions.screen_relax must be in (0, 1]");
  if (scan_alignment_voxels < 12) return InvalidArgumentError("CompletionOptions.scan_alignment_voxels must be >= 12");
  return Status::Ok();
}

void RelationsBetweenInstances(const std::vector<RigidTransform>& instances, const Eigen::Vector3d& reference,
                               const Eigen::Vector3d& centre, double tolerance, std::size_t neighbours,
                               std::vector<std::pair<RigidTransform, int>>& relations) {
  std::vector<Eigen::Vector3d> at;
  at.reserve(instances.size());
  for (const auto& t : instances) at.push_back(t.Apply(reference));
  std::vector<std::pair<double, std::size_t>> by_distance;
  for (std::size_t i = 0; i < instances.size(); ++i) {
    by_distance.clear();
    for (std::size_t j = 0; j < instances.size(); ++j)
      if (j != i) by_distance.emplace_back((at[j] - at[i]).squaredNorm(), j);
    const std::size_t k = std::min(neighbours, by_distance.size());
    std::partial_sort(by_distance.begin(), by_distance.begin() + static_cast<std::ptrdiff_t>(k), by_distance.end());
    for (std::size_t n = 0; n < k; ++n) {
      const RigidTransform r = instances[by_distance[n].second] * instances[i].Inverse();
      const Eigen::Vector3d moved = r.Apply(centre);
      bool merged = false;
      for (auto& [e, count] : relations) {
        if (e.is_reflection() != r.is_reflection() || e.RotationAngleTo(r) > 2.0 * M_PI / 180.0) continue;
        if ((e.Apply(centre) - moved).norm() > tolerance) continue;
        ++count;
        merged = true;
        break;
      }
      if (!merged) relations.emplace_back(r, 1);
    }
  }
}

bool IsTranslation(const RigidTransform& t) {
  constexpr double kStraight = 2.0 * M_PI / 180.0;
  return !t.is_reflection() && t.RotationAngleTo(RigidTransform()) <= kStraight;
}

std::vector<RigidTransform> CompletionMaps(const std::vector<std::pair<RigidTransform, int>>& relations,
                                           const Eigen::Vector3d& centre, double tolerance, std::size_t doubled_steps) {
  constexpr int kLatticeStepSeen = 3;
  std::vector<RigidTransform> out;
  out.reserve(relations.size() + doubled_steps);
  for (const auto& [t, n] : relations) out.push_back(t);
  for (std::size_t i = 0, doubled = 0; i < relations.size() && doubled < doubled_steps; ++i) {
    const auto& [t, n] = relations[i];
    if (!IsTranslation(t) || n < kLatticeStepSeen) continue;
    ++doubled;
    const RigidTransform twice = RigidTransform::Translation(2 * t.translation());
    const bool known = std::any_of(out.begin(), out.end(), [&](const RigidTransform& e) {
      return IsTranslation(e) && (e.Apply(centre) - twice.Apply(centre)).norm() <= tolerance;
    });
    if (!known) out.push_back(twice);
  }
  return out;
}

namespace {


struct Voxel {
  Eigen::Vector3i key = Eigen::Vector3i::Zero();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit mean normal
  bool flat = true;
};

// The urshape's voxels, in the order their first point appears (deterministic); `grid` gets
// each voxel's index in the result.
std::vector<Voxel> UrshapeVoxels(const PointCloud& cloud, const std::vector<std::uint32_t>& points, SparseVoxelGrid& grid) {
  struct Sum {
    Eigen::Vector3d position = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
    std::size_t count = 0;
  };
  std::vector<Voxel> out;
  std::vector<Sum> sums;
  for (std::uint32_t i : points) {
    const Eigen::Vector3d p = cloud.positions[i].cast<double>();
    const Eigen::Vector3i k = grid.IndexOf(p);
    std::int32_t slot = grid.Get(k);
    if (slot < 0) {
      slot = static_cast<std::int32_t>(out.size());
      grid.Set(k, slot);
      out.emplace_back();
      out.back().key = k;
      sums.emplace_back();
    }
    Sum& sum = sums[static_cast<std::size_t>(slot)];
    sum.position += p;
    if (cloud.has_normals()) sum.normal += cloud.normals[i].cast<double>();
    ++sum.count;
  }
  for (std::size_t v = 0; v < out.size(); ++v) {
    const Sum& sum = sums[v];
    out[v].centroid = sum.position / static_cast<double>(sum.count);
    const double len = sum.normal.norm();
    out[v].normal = len > 0 ? Eigen::Vector3d(sum.normal / len) : Eigen::Vector3d::UnitZ();
    out[v].flat = len >= kFlatNormalLength * static_cast<double>(sum.count);
  }
  return out;
}

}  // namespace

StatusOr<std::size_t> CompleteInstances(const PointCloud& cloud, const KdTree& tree, const LineMatcher& matcher,
                                        const std::vector<RigidTransform>& maps, double voxel_size,
                                        double max_normal_angle_deg, double near, const CompletionOptions& options,
                                        CompletableSymmetry s, std::vector<std::int32_t>& point_symmetry,
                                        std::vector<std::int32_t>& point_instance, Progress& progress,
                                        CompletionStats* stats) {
  CompletionStats local;
  CompletionStats& st = stats != nullptr ? *stats : local;
  st = {};
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!s.urshape_points || !s.instances || !s.instance_points || s.instances->empty() ||
      s.instance_points->size() != s.instances->size() || s.id < 0)
    return InvalidArgumentError("CompleteInstances: the symmetry is incomplete");
  if (point_symmetry.size() != cloud.size() || point_instance.size() != cloud.size())
    return InvalidArgumentError("CompleteInstances: the labels do not match the cloud");
  if (!(voxel_size > 0) || !(near > 0)) return InvalidArgumentError("CompleteInstances: voxel_size and near must be > 0");
  if (options.max_line_scores == 0 || maps.empty() || !cloud.has_normals()) return std::size_t{0};
  const double h = voxel_size;
  SparseVoxelGrid grid(h, -1);  // urshape voxel -> its index in `voxels`
  const std::vector<Voxel> voxels = UrshapeVoxels(cloud, *s.urshape_points, grid);
  if (voxels.empty()) return std::size_t{0};
  const double cos_max = std::cos(max_normal_angle_deg * M_PI / 180.0);
  const std::vector<ScanSample> alignment_samples = AlignmentSamples(cloud, *s.urshape_points, h, options.scan_alignment_voxels);
  const ScanAlignmentOptions scan_alignment{.iterations = std::max(options.scan_alignment_iterations, 1), .reach = h,
                                            .max_normal_angle_deg = max_normal_angle_deg};
  const double min_score = matcher.options().min_match_score;
  const bool has_base = s.base0 < matcher.features().bases.size();
  std::vector<RigidTransform>& instances = *s.instances;
  // Placements already held or tried: where the reference lands and how the urshape is turned.
  // A target is tried once per orientation: the most common map to reach a place can turn the
  // urshape wrongly (a lintel's step applied to a balcony), and a later one right.
  std::vector<RigidTransform> taken(instances.begin(), instances.end());
  auto is_taken = [&](const RigidTransform& T) {
    const Eigen::Vector3d at = T.Apply(s.reference);
    for (const auto& x : taken)
      if ((x.Apply(s.reference) - at).squaredNorm() < h * h && x.is_reflection() == T.is_reflection() &&
          x.RotationAngleTo(T) < options.same_turn_deg * M_PI / 180.0)
        return true;
    return false;
  };
  std::vector<Neighbor> nb;
  auto nearest_free = [&](const Eigen::Vector3d& at, double radius, bool& claimed) {
    tree.Knn(at.cast<float>(), 1, nb, static_cast<float>(radius));
    claimed = !nb.empty() && point_symmetry[nb[0].first] >= 0;
    return !nb.empty() && !claimed;
  };
  // The sum of the unclaimed points' normals among the k nearest to q within radius, and their
  // count (`nb` is the caller's: candidates are judged in parallel).
  auto free_normals = [&](const Eigen::Vector3d& q, int k, double radius, std::vector<Neighbor>& nb, std::size_t& free) {
    tree.Knn(q.cast<float>(), k, nb, static_cast<float>(radius));
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    free = 0;
    for (const auto& [j, d2] : nb) {
      if (point_symmetry[j] >= 0) continue;
      n += cloud.normals[j].cast<double>();
      ++free;
    }
    return n;
  };
  auto edge_at = [&](const Eigen::Vector3d& q, std::vector<Neighbor>& nb) {
    std::size_t free = 0;
    const Eigen::Vector3d n = free_normals(q, 16, 0.5 * h, nb, free);
    return free >= 4 && n.norm() < kFlatNormalLength * static_cast<double>(free);
  };
  // The screen (CompletionOptions::screen_voxels): where a placement stands before alignment
  // (a few cm off, under a voxel) already tells most of the misplaced ones.
  const std::size_t screen_stride = std::max<std::size_t>(1, voxels.size() / std::max<std::size_t>(1, options.screen_voxels));
  const double screen_support = options.screen_relax * options.min_support;
  const double screen_claimed = 1 - options.screen_relax * (1 - options.max_claimed);
  const double cos_screen = std::cos(std::min(90.0, 2 * max_normal_angle_deg) * M_PI / 180.0);
  // Whether the scan reproduces the urshape under T: judged on every `stride`-th voxel, against
  // `min_support` and `max_claimed` (the screen before alignment relaxes both). stride 0 = the
  // screen: every max(1, voxels / screen_voxels)-th voxel, normals within twice the angle, and
  // not the non-flat ones on their own.
  auto supported = [&](const RigidTransform& T, std::size_t stride, double min_support, double max_claimed) {
    std::vector<Neighbor> nb;
    std::size_t support = 0, support_non_flat = 0, claimed = 0, claimed_non_flat = 0, all = 0, non_flat_seen = 0;
    const bool screen = stride == 0;
    for (std::size_t vi = 0; vi < voxels.size(); vi += screen ? screen_stride : stride) {
      const Voxel& v = voxels[vi];
      ++all;
      non_flat_seen += v.flat ? 0 : 1;
      std::size_t free = 0;
      const Eigen::Vector3d n = free_normals(T.Apply(v.centroid), 4, h, nb, free);
      if (!nb.empty() && free == 0) {
        ++claimed;
        claimed_non_flat += v.flat ? 0 : 1;
      }
      if (free == 0 || n.norm() == 0) continue;
      // A non-flat voxel's mean normal depends on which of its faces the scanner saw, which
      // differs between instances seen from different stations: an edge also agrees with an edge
      // (free points within half a voxel whose normals spread as much as a non-flat voxel's).
      if (n.normalized().dot(T.ApplyToVector(v.normal)) < (screen ? cos_screen : cos_max) &&
          (v.flat || !edge_at(T.Apply(v.centroid), nb)))
        continue;
      ++support;
      support_non_flat += v.flat ? 0 : 1;
    }
    // Voxels landing on claimed points (an urshape's margin reaches into the neighbours) are
    // judged by the rest.
    spdlog::trace("completion: symmetry {} at ({:.3f}, {:.3f}, {:.3f}), every {}: {} voxels ({} non-flat), {} on claimed points "
                  "({} non-flat), {} reproduced ({} non-flat)", s.id, T.Apply(s.reference).x(), T.Apply(s.reference).y(),
                  T.Apply(s.reference).z(), stride, all, non_flat_seen, claimed, claimed_non_flat, support, support_non_flat);
    if (static_cast<double>(claimed) > max_claimed * static_cast<double>(all)) return false;
    if (static_cast<double>(support) < min_support * static_cast<double>(all - claimed)) return false;
    // The screen skips this: an edge is where a placement a few cm off shows most.
    const std::size_t free_non_flat = non_flat_seen - claimed_non_flat;
    return screen || free_non_flat == 0 || static_cast<double>(support_non_flat) >= min_support * static_cast<double>(free_non_flat);
  };
  // Claims the free points that map back into (or within 0.1 voxel of) an urshape voxel; undone
  // when too few. The margin keeps points on a voxel face, which round either way.
  const double margin = 0.1 * h;
  const double reach = (0.5 * std::sqrt(3.0) + 0.2) * h;
  auto inside = [&](const Eigen::Vector3d& u) {
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d o((c & 1) ? margin : -margin, (c & 2) ? margin : -margin, (c & 4) ? margin : -margin);
      if (grid.IsSet(grid.IndexOf(u + o))) return true;
    }
    return false;
  };
  auto claim = [&](const RigidTransform& T, std::int32_t instance) {
    const RigidTransform back = T.Inverse();
    std::vector<std::uint32_t> claimed;
    for (const Voxel& v : voxels) {
      const Eigen::Vector3d centre = grid.CenterOf(v.key);
      tree.Radius(T.Apply(centre).cast<float>(), static_cast<float>(reach), nb);
      for (const auto& [j, d2] : nb) {
        if (point_symmetry[j] >= 0 || !inside(back.Apply(cloud.positions[j].cast<double>()))) continue;
        point_symmetry[j] = s.id;
        point_instance[j] = instance;
        claimed.push_back(j);
      }
    }
    const double need = options.min_instance_fraction * static_cast<double>((*s.instance_points)[0]);
    if (claimed.empty() || static_cast<double>(claimed.size()) < need) {
      for (std::uint32_t j : claimed) point_symmetry[j] = point_instance[j] = -1;
      return std::size_t{0};
    }
    return claimed.size();
  };
  // Rounds: every map on every instance not yet expanded (the instances a round adds are
  // expanded by the next), the candidates aligned and judged in parallel against the labels as
  // the round starts, then claimed one by one in order (a later one takes only what is left).
  std::size_t scores = 0, added = 0, expanded = 0;
  while (scores < options.max_line_scores && expanded < instances.size()) {
    std::vector<RigidTransform> candidates;
    const std::size_t sources = instances.size();
    for (std::size_t r = 0; r < maps.size() && scores < options.max_line_scores; ++r) {
      for (std::size_t i = expanded; i < sources && scores < options.max_line_scores; ++i) {
        const RigidTransform T = maps[r] * instances[i];
        const Eigen::Vector3d at = T.Apply(s.reference);
        bool on_claimed = false;
        if (is_taken(T) || !nearest_free(at, near, on_claimed)) continue;
        taken.push_back(T);
        ++scores;
        candidates.push_back(T);
      }
    }
    expanded = sources;
    st.tried += candidates.size();
    enum Outcome : char { kScreenedOut, kUnaligned, kUnsupported, kSupported };
    std::vector<char> ok(candidates.size(), kScreenedOut);
    tbb::parallel_for(std::size_t{0}, candidates.size(), [&](std::size_t c) {
      RigidTransform& T = candidates[c];
      // Symmetries from the lattice search have no base: the scan's support decides alone.
      // Otherwise B0's lines align the prediction first (a composed map is a few cm off, which
      // the non-flat voxels at edges notice), and must not slide it elsewhere.
      const Eigen::Vector3d at = T.Apply(s.reference);
      if (options.screen_voxels > 0 && !supported(T, 0, screen_support, screen_claimed)) return;
      ok[c] = kUnaligned;
      bool aligned = false;
      if (has_base) {
        const LineMatch m = matcher.Align(s.base0, T, options.coarse_alignment);
        if (m.score >= min_score && (m.transform.Apply(s.reference) - at).norm() <= h) T = m.transform, aligned = true;
      }
      // The scan itself aligns what B0's lines could not (their normals follow the faces a
      // scanner saw, which differ between stations) and refines what they did.
      double scan_moved = -1;  // for the trace: how far the scan alignment moved the reference (-1: failed)
      if (options.scan_alignment_iterations > 0) {
        const auto on_scan = AlignOnScan(cloud, tree, alignment_samples, T, scan_alignment);
        if (on_scan.ok() && *on_scan) scan_moved = ((*on_scan)->Apply(s.reference) - at).norm();
        if (scan_moved >= 0 && scan_moved <= h) T = **on_scan, aligned = true;
      }
      if (has_base && !aligned) {
        spdlog::trace("completion: symmetry {} at ({:.3f}, {:.3f}, {:.3f}): neither B0's lines nor the scan align it (scan "
                      "alignment moved it {:.3f})", s.id, at.x(), at.y(), at.z(), scan_moved);
        return;
      }
      ok[c] = supported(T, 1, options.min_support, options.max_claimed) ? kSupported : kUnsupported;
    });
    const std::size_t before = added;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      st.screened_out += ok[c] == kScreenedOut;
      st.unaligned += ok[c] == kUnaligned;
      st.unsupported += ok[c] == kUnsupported;
      if (ok[c] != kSupported) continue;
      const std::size_t points = claim(candidates[c], static_cast<std::int32_t>(instances.size()));
      if (points == 0) {
        ++st.too_small;
        continue;
      }
      instances.push_back(candidates[c]);
      s.instance_points->push_back(points);
      ++added;
    }
    st.added = added;
    if (progress.was_interrupted()) return CancelledError("CompleteInstances: cancelled");
    if (added == before) break;
  }
  return added;
}

}  // namespace symscan
