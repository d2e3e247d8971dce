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

namespace {

// One CompleteInstances call: the urshape's voxels and the placements held or tried, and the
// tests a placement must pass. Rounds: every map on every instance not yet expanded (the
// instances a round adds are expanded by the next), the candidates aligned and judged in
// parallel against the labels as the round starts, then claimed one by one in order (a later
// one takes only what is left).
class InstanceCompleter {
 public:
  InstanceCompleter(const PointCloud& cloud, const KdTree& tree, const LineMatcher& matcher,
                    const std::vector<RigidTransform>& maps, double voxel_size,
                    double max_normal_angle_deg, double near, const CompletionOptions& options, const CompletableSymmetry& s,
                    std::vector<std::int32_t>& point_symmetry, std::vector<std::int32_t>& point_instance)
      : cloud_(cloud), tree_(tree), matcher_(matcher), maps_(maps), h_(voxel_size), max_normal_angle_deg_(max_normal_angle_deg), near_(near),
        o_(options), s_(s), point_symmetry_(point_symmetry), point_instance_(point_instance), grid_(voxel_size, -1),
        voxels_(UrshapeVoxels(cloud, *s.urshape_points, grid_)),
        cos_max_(std::cos(max_normal_angle_deg * M_PI / 180.0)),
        alignment_samples_(AlignmentSamples(cloud, *s.urshape_points, voxel_size, options.scan_alignment_voxels)),
        has_base_(s.base0 < matcher.features().bases.size()),
        screen_stride_(std::max<std::size_t>(1, voxels_.size() / std::max<std::size_t>(1, options.screen_voxels))),
        screen_support_(options.screen_relax * options.min_support),
        screen_claimed_(1 - options.screen_relax * (1 - options.max_claimed)),
        cos_screen_(std::cos(std::min(90.0, 2 * max_normal_angle_deg) * M_PI / 180.0)),
        instances_(*s.instances),
        taken_(s.instances->begin(), s.instances->end()) {}

  bool empty() const { return voxels_.empty(); }

  // One round; returns whether it added an instance.
  bool Round(CompletionResult& result) {
    std::vector<RigidTransform> candidates = Propose();
    result.stats.tried += candidates.size();
    const std::vector<char> outcome = Judge(candidates);
    const std::size_t before = result.instances.size();
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      result.stats.screened_out += outcome[c] == kScreenedOut;
      result.stats.unaligned += outcome[c] == kUnaligned;
      result.stats.unsupported += outcome[c] == kUnsupported;
      if (outcome[c] != kSupported) continue;
      const std::size_t points = Claim(candidates[c], static_cast<std::int32_t>(instances_.size()));
      if (points == 0) {
        ++result.stats.too_small;
        continue;
      }
      instances_.push_back(candidates[c]);
      result.instances.push_back(candidates[c]);
      result.instance_points.push_back(points);
    }
    result.stats.added = result.instances.size();
    return result.instances.size() > before;
  }

  bool Exhausted() const { return scores_ >= o_.max_line_scores || expanded_ >= instances_.size(); }

 private:
  enum Outcome : char { kScreenedOut, kUnaligned, kUnsupported, kSupported };

  // Placements already held or tried: where the reference lands and how the urshape is turned.
  // A target is tried once per orientation: the most common map to reach a place can turn the
  // urshape wrongly (a lintel's step applied to a balcony), and a later one right.
  bool IsTaken(const RigidTransform& T) const {
    const Eigen::Vector3d at = T.Apply(s_.reference);
    for (const auto& x : taken_)
      if ((x.Apply(s_.reference) - at).squaredNorm() < h_ * h_ && x.is_reflection() == T.is_reflection() &&
          x.RotationAngleTo(T) < o_.same_turn_deg * M_PI / 180.0)
        return true;
    return false;
  }

  bool NearestFree(const Eigen::Vector3d& at) {
    tree_.Knn(at.cast<float>(), 1, nb_, static_cast<float>(near_));
    return !nb_.empty() && point_symmetry_[nb_[0].first] < 0;
  }

  // Every map on every instance not yet expanded, at free geometry, not held or tried before.
  std::vector<RigidTransform> Propose() {
    std::vector<RigidTransform> candidates;
    const std::size_t sources = instances_.size();
    for (std::size_t r = 0; r < maps_.size() && scores_ < o_.max_line_scores; ++r) {
      for (std::size_t i = expanded_; i < sources && scores_ < o_.max_line_scores; ++i) {
        const RigidTransform T = maps_[r] * instances_[i];
        if (IsTaken(T) || !NearestFree(T.Apply(s_.reference))) continue;
        taken_.push_back(T);
        ++scores_;
        candidates.push_back(T);
      }
    }
    expanded_ = sources;
    return candidates;
  }

  // The sum of the unclaimed points' normals among the k nearest to q within radius, and their
  // count (`nb` is the caller's: candidates are judged in parallel).
  Eigen::Vector3d FreeNormals(const Eigen::Vector3d& q, int k, double radius, std::vector<Neighbor>& nb,
                              std::size_t& free) const {
    tree_.Knn(q.cast<float>(), k, nb, static_cast<float>(radius));
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    free = 0;
    for (const auto& [j, d2] : nb) {
      if (point_symmetry_[j] >= 0) continue;
      n += cloud_.normals[j].cast<double>();
      ++free;
    }
    return n;
  }

  bool EdgeAt(const Eigen::Vector3d& q, std::vector<Neighbor>& nb) const {
    std::size_t free = 0;
    const Eigen::Vector3d n = FreeNormals(q, 16, 0.5 * h_, nb, free);
    return free >= 4 && n.norm() < kFlatNormalLength * static_cast<double>(free);
  }

  // Whether the scan reproduces the urshape under T: judged on every `stride`-th voxel, against
  // `min_support` and `max_claimed`. stride 0 = the screen (CompletionOptions::screen_voxels):
  // every max(1, voxels / screen_voxels)-th voxel, both limits relaxed, normals within twice the
  // angle, and not the non-flat ones on their own -- where a placement stands before alignment
  // (a few cm off, under a voxel) already tells most of the misplaced ones.
  bool Supported(const RigidTransform& T, std::size_t stride) const {
    const bool screen = stride == 0;
    const double min_support = screen ? screen_support_ : o_.min_support;
    const double max_claimed = screen ? screen_claimed_ : o_.max_claimed;
    std::vector<Neighbor> nb;
    std::size_t support = 0, support_non_flat = 0, claimed = 0, claimed_non_flat = 0, all = 0, non_flat_seen = 0;
    for (std::size_t vi = 0; vi < voxels_.size(); vi += screen ? screen_stride_ : stride) {
      const Voxel& v = voxels_[vi];
      ++all;
      non_flat_seen += v.flat ? 0 : 1;
      std::size_t free = 0;
      const Eigen::Vector3d n = FreeNormals(T.Apply(v.centroid), 4, h_, nb, free);
      if (!nb.empty() && free == 0) {
        ++claimed;
        claimed_non_flat += v.flat ? 0 : 1;
      }
      if (free == 0 || n.norm() == 0) continue;
      // A non-flat voxel's mean normal depends on which of its faces the scanner saw, which
      // differs between instances seen from different stations: an edge also agrees with an edge
      // (free points within half a voxel whose normals spread as much as a non-flat voxel's).
      if (n.normalized().dot(T.ApplyToVector(v.normal)) < (screen ? cos_screen_ : cos_max_) &&
          (v.flat || !EdgeAt(T.Apply(v.centroid), nb)))
        continue;
      ++support;
      support_non_flat += v.flat ? 0 : 1;
    }
    // Voxels landing on claimed points (an urshape's margin reaches into the neighbours) are
    // judged by the rest.
    spdlog::trace("completion: symmetry {} at ({:.3f}, {:.3f}, {:.3f}), every {}: {} voxels ({} non-flat), {} on claimed points "
                  "({} non-flat), {} reproduced ({} non-flat)", s_.id, T.Apply(s_.reference).x(), T.Apply(s_.reference).y(),
                  T.Apply(s_.reference).z(), stride, all, non_flat_seen, claimed, claimed_non_flat, support, support_non_flat);
    if (static_cast<double>(claimed) > max_claimed * static_cast<double>(all)) return false;
    if (static_cast<double>(support) < min_support * static_cast<double>(all - claimed)) return false;
    // The screen skips this: an edge is where a placement a few cm off shows most.
    const std::size_t free_non_flat = non_flat_seen - claimed_non_flat;
    return screen || free_non_flat == 0 || static_cast<double>(support_non_flat) >= min_support * static_cast<double>(free_non_flat);
  }

  // Screens, aligns (B0's lines, then the scan) and judges candidate T, which the alignment moves.
  Outcome JudgeOne(RigidTransform& T) const {
    // Symmetries from the lattice search have no base: the scan's support decides alone.
    // Otherwise B0's lines align the prediction first (a composed map is a few cm off, which the
    // non-flat voxels at edges notice), and must not slide it elsewhere.
    const Eigen::Vector3d at = T.Apply(s_.reference);
    if (o_.screen_voxels > 0 && !Supported(T, 0)) return kScreenedOut;
    bool aligned = false;
    if (has_base_) {
      const LineMatch m = matcher_.Align(s_.base0, T, o_.coarse_alignment);
      if (m.score >= matcher_.options().min_match_score && (m.transform.Apply(s_.reference) - at).norm() <= h_)
        T = m.transform, aligned = true;
    }
    // The scan itself aligns what B0's lines could not (their normals follow the faces a scanner
    // saw, which differ between stations) and refines what they did.
    double scan_moved = -1;  // for the trace: how far the scan alignment moved the reference (-1: failed)
    if (o_.scan_alignment_iterations > 0) {
      const ScanAlignmentOptions scan_alignment{.iterations = std::max(o_.scan_alignment_iterations, 1), .reach = h_,
                                                .max_normal_angle_deg = max_normal_angle_deg_};
      const auto on_scan = AlignOnScan(cloud_, tree_, alignment_samples_, T, scan_alignment);
      if (on_scan.ok() && *on_scan) scan_moved = ((*on_scan)->Apply(s_.reference) - at).norm();
      if (scan_moved >= 0 && scan_moved <= h_) T = **on_scan, aligned = true;
    }
    if (has_base_ && !aligned) {
      spdlog::trace("completion: symmetry {} at ({:.3f}, {:.3f}, {:.3f}): neither B0's lines nor the scan align it (scan "
                    "alignment moved it {:.3f})", s_.id, at.x(), at.y(), at.z(), scan_moved);
      return kUnaligned;
    }
    return Supported(T, 1) ? kSupported : kUnsupported;
  }

  std::vector<char> Judge(std::vector<RigidTransform>& candidates) const {
    std::vector<char> outcome(candidates.size(), kScreenedOut);
    tbb::parallel_for(std::size_t{0}, candidates.size(), [&](std::size_t c) { outcome[c] = JudgeOne(candidates[c]); });
    return outcome;
  }

  // Whether urshape-frame point u lies in (or within 0.1 voxel of) an urshape voxel. The margin
  // keeps points on a voxel face, which round either way.
  bool Inside(const Eigen::Vector3d& u) const {
    const double margin = 0.1 * h_;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d o((c & 1) ? margin : -margin, (c & 2) ? margin : -margin, (c & 4) ? margin : -margin);
      if (grid_.IsSet(grid_.IndexOf(u + o))) return true;
    }
    return false;
  }

  // Claims the free points that map back inside the urshape; undone when too few. Returns the
  // points claimed (0: undone).
  std::size_t Claim(const RigidTransform& T, std::int32_t instance) {
    const double reach = (0.5 * std::sqrt(3.0) + 0.2) * h_;
    const RigidTransform back = T.Inverse();
    std::vector<std::uint32_t> claimed;
    for (const Voxel& v : voxels_) {
      const Eigen::Vector3d centre = grid_.CenterOf(v.key);
      tree_.Radius(T.Apply(centre).cast<float>(), static_cast<float>(reach), nb_);
      for (const auto& [j, d2] : nb_) {
        if (point_symmetry_[j] >= 0 || !Inside(back.Apply(cloud_.positions[j].cast<double>()))) continue;
        point_symmetry_[j] = s_.id;
        point_instance_[j] = instance;
        claimed.push_back(j);
      }
    }
    const double need = o_.min_instance_fraction * static_cast<double>((*s_.instance_points)[0]);
    if (claimed.empty() || static_cast<double>(claimed.size()) < need) {
      for (std::uint32_t j : claimed) point_symmetry_[j] = point_instance_[j] = -1;
      return 0;
    }
    return claimed.size();
  }

  const PointCloud& cloud_;
  const KdTree& tree_;
  const LineMatcher& matcher_;
  const std::vector<RigidTransform>& maps_;
  const double h_, max_normal_angle_deg_, near_;
  const CompletionOptions& o_;
  const CompletableSymmetry& s_;
  std::vector<std::int32_t>& point_symmetry_;
  std::vector<std::int32_t>& point_instance_;
  SparseVoxelGrid grid_;  // urshape voxel -> its index in `voxels_`
  const std::vector<Voxel> voxels_;
  const double cos_max_;
  const std::vector<ScanSample> alignment_samples_;
  const bool has_base_;
  const std::size_t screen_stride_;
  const double screen_support_, screen_claimed_, cos_screen_;
  std::vector<RigidTransform> instances_;  // the symmetry's and those added
  std::vector<RigidTransform> taken_;
  std::vector<Neighbor> nb_;
  std::size_t scores_ = 0, expanded_ = 0;
};

}  // namespace

StatusOr<CompletionResult> CompleteInstances(const PointCloud& cloud, const KdTree& tree, const LineMatcher& matcher,
                                             const std::vector<RigidTransform>& maps, double voxel_size,
                                             double max_normal_angle_deg, double near, const CompletionOptions& options,
                                             const CompletableSymmetry& s, std::vector<std::int32_t>& point_symmetry,
                                             std::vector<std::int32_t>& point_instance, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!s.urshape_points || !s.instances || !s.instance_points || s.instances->empty() ||
      s.instance_points->size() != s.instances->size() || s.id < 0)
    return InvalidArgumentError("CompleteInstances: the symmetry is incomplete");
  if (point_symmetry.size() != cloud.size() || point_instance.size() != cloud.size())
    return InvalidArgumentError("CompleteInstances: the labels do not match the cloud");
  if (!(voxel_size > 0) || !(near > 0)) return InvalidArgumentError("CompleteInstances: voxel_size and near must be > 0");
  CompletionResult result;
  if (options.max_line_scores == 0 || maps.empty() || !cloud.has_normals()) return result;
  InstanceCompleter completer(cloud, tree, matcher, maps, voxel_size, max_normal_angle_deg, near, options, s, point_symmetry,
                              point_instance);
  if (completer.empty()) return result;
  while (!completer.Exhausted()) {
    const bool grew = completer.Round(result);
    if (progress.was_interrupted()) return CancelledError("CompleteInstances: cancelled");
    if (!grew) break;
  }
  return result;
}

}  // namespace symscan
