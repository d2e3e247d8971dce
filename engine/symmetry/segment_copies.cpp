#include "engine/symmetry/segment_copies.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <unordered_map>

#include <Eigen/Eigenvalues>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include "engine/core/union_find.h"
#include "engine/spatial/kd_tree.h"
#include "engine/symmetry/align_on_scan.h"
#include "engine/symmetry/concave_split.h"

namespace symscan {

namespace {

constexpr std::size_t kSamples = 400;       // alignment and cover samples per segment
constexpr std::size_t kRankSamples = 48;    // samples ranking the initial rotations
constexpr int kCoarseIterations = 10, kFineIterations = 6;

struct Segment {
  std::vector<std::uint32_t> points;  // ascending
  std::size_t cells = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();  // principal axes (columns), largest first, right-handed
  Eigen::Vector3d spread = Eigen::Vector3d::Zero();     // sqrt of the variances along them
  PointCloud sub;                                       // its points and normals
  std::unique_ptr<KdTree> tree;                         // over sub.positions
  std::vector<ScanSample> samples;                      // AlignmentSamples, scan frame
};

struct Match {
  bool found = false;
  RigidTransform transform;
  double forward = 0, backward = 0;
  double Worse() const { return std::min(forward, backward); }
};

void Describe(const PointCloud& cloud, double cell, Segment& s) {
  const double n = static_cast<double>(s.points.size());
  for (std::uint32_t p : s.points) s.centroid += cloud.positions[p].cast<double>();
  s.centroid /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::uint32_t p : s.points) {
    const Eigen::Vector3d d = cloud.positions[p].cast<double>() - s.centroid;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / n);
  for (int k = 0; k < 3; ++k) {
    s.frame.col(k) = eig.eigenvectors().col(2 - k);
    s.spread[k] = std::sqrt(std::max(0.0, eig.eigenvalues()[2 - k]));
  }
  if (s.frame.determinant() < 0) s.frame.col(2) = -s.frame.col(2);
  s.sub.positions.reserve(s.points.size());
  s.sub.normals.reserve(s.points.size());
  for (std::uint32_t p : s.points) {
    s.sub.positions.push_back(cloud.positions[p]);
    s.sub.normals.push_back(cloud.normals[p]);
  }
  s.tree = std::make_unique<KdTree>(s.sub.positions);
  s.samples = AlignmentSamples(cloud, s.points, cell, kSamples);
}

// Segments of the free, non-support points: their cells, linked within `link` cell steps.
std::vector<std::vector<std::uint32_t>> SplitSegments(const PointCells& cells, const std::vector<char>& keep, int link) {
  const std::size_t nc = cells.cells();
  std::vector<char> used(nc, 0);
  for (std::size_t c = 0; c < nc; ++c)
    for (std::uint32_t k = cells.start[c]; k < cells.start[c + 1] && !used[c]; ++k) used[c] = keep[cells.order[k]];
  UnionFind uf(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    if (!used[c]) continue;
    const Eigen::Vector3i at = cells.index[c];
    for (int dx = -link; dx <= link; ++dx)
      for (int dy = -link; dy <= link; ++dy)
        for (int dz = -link; dz <= link; ++dz) {
          const std::int32_t q = cells.grid.Get(at + Eigen::Vector3i(dx, dy, dz));
          if (q > static_cast<std::int32_t>(c) && used[q]) uf.Join(static_cast<std::uint32_t>(c), static_cast<std::uint32_t>(q));
        }
  }
  std::vector<std::int32_t> slot(nc, -1);
  std::vector<std::vector<std::uint32_t>> out;
  for (std::size_t c = 0; c < nc; ++c) {
    if (!used[c]) continue;
    const std::uint32_t root = uf.Find(static_cast<std::uint32_t>(c));
    if (slot[root] < 0) {
      slot[root] = static_cast<std::int32_t>(out.size());
      out.emplace_back();
    }
    auto& seg = out[static_cast<std::size_t>(slot[root])];
    for (std::uint32_t k = cells.start[c]; k < cells.start[c + 1]; ++k)
      if (keep[cells.order[k]]) seg.push_back(cells.order[k]);
  }
  for (auto& seg : out) std::sort(seg.begin(), seg.end());
  return out;
}

// The same within each mesh piece: a segment never spans two pieces (parts per point, -1 =
// none). Cost: the cells each piece touches, times the link neighbourhood.
std::vector<std::vector<std::uint32_t>> SplitSegmentsByPart(const PointCells& cells, const std::vector<char>& keep,
                                                            std::span<const std::int32_t> parts, int link) {
  std::vector<std::vector<std::uint32_t>> by_part;
  for (std::size_t p = 0; p < keep.size(); ++p) {
    if (!keep[p] || parts[p] < 0) continue;
    const auto k = static_cast<std::size_t>(parts[p]);
    if (k >= by_part.size()) by_part.resize(k + 1);
    by_part[k].push_back(static_cast<std::uint32_t>(p));
  }
  std::vector<std::vector<std::uint32_t>> out;
  std::vector<std::int32_t> local(cells.cells(), -1);  // cell -> index within the piece; reset per piece
  for (const std::vector<std::uint32_t>& pts : by_part) {
    if (pts.empty()) continue;
    std::vector<std::int32_t> cell_ids;
    for (std::uint32_t p : pts) {
      std::int32_t& l = local[static_cast<std::size_t>(cells.cell_of[p])];
      if (l < 0) l = static_cast<std::int32_t>(cell_ids.size()), cell_ids.push_back(cells.cell_of[p]);
    }
    UnionFind uf(cell_ids.size());
    for (std::size_t i = 0; i < cell_ids.size(); ++i) {
      const Eigen::Vector3i at = cells.index[static_cast<std::size_t>(cell_ids[i])];
      for (int dx = -link; dx <= link; ++dx)
        for (int dy = -link; dy <= link; ++dy)
          for (int dz = -link; dz <= link; ++dz) {
            const std::int32_t q = cells.grid.Get(at + Eigen::Vector3i(dx, dy, dz));
            if (q < 0) continue;
            const std::int32_t l = local[static_cast<std::size_t>(q)];
            if (l > static_cast<std::int32_t>(i)) uf.Join(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(l));
          }
    }
    std::vector<std::int32_t> slot(cell_ids.size(), -1);
    for (std::uint32_t p : pts) {
      const std::uint32_t root = uf.Find(static_cast<std::uint32_t>(local[static_cast<std::size_t>(cells.cell_of[p])]));
      if (slot[root] < 0) slot[root] = static_cast<std::int32_t>(out.size()), out.emplace_back();
      out[static_cast<std::size_t>(slot[root])].push_back(p);
    }
    for (std::int32_t c : cell_ids) local[static_cast<std::size_t>(c)] = -1;
  }
  return out;  // each ascending, as the pieces' points are
}

// Rotations carrying a's principal frame onto b's: each spun about each axis, plain and mirrored.
std::vector<Eigen::Matrix3d> InitialRotations(const Segment& a, const Segment& b, int spin_steps) {
  std::vector<Eigen::Matrix3d> out;
  const Eigen::Matrix3d mirror = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  for (int reflect = 0; reflect < 2; ++reflect)
    for (int axis = 0; axis < 3; ++axis)
      for (int k = 0; k < spin_steps; ++k) {
        if (axis > 0 && k == 0) continue;  // the unspun frame once
        const Eigen::Matrix3d spin =
            Eigen::AngleAxisd(2 * M_PI * k / spin_steps, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
        const Eigen::Matrix3d q = reflect ? Eigen::Matrix3d(spin * mirror) : spin;
        out.push_back(b.frame * q * a.frame.transpose());
      }
  return out;
}

double Cover(const std::vector<ScanSample>& samples, const RigidTransform& t, const KdTree& tree, double tol) {
  if (samples.empty()) return 0;
  std::vector<Neighbor> nb;
  std::size_t hit = 0;
  for (const ScanSample& s : samples) {
    tree.Knn(t.Apply(s.position).cast<float>(), 1, nb, static_cast<float>(tol));
    hit += !nb.empty();
  }
  return static_cast<double>(hit) / static_cast<double>(samples.size());
}

double RankDistance(const Segment& a, const Segment& b, const RigidTransform& t, double cap) {
  const std::size_t n = a.samples.size(), step = std::max<std::size_t>(1, n / kRankSamples);
  std::vector<Neighbor> nb;
  double sum = 0;
  std::size_t used = 0;
  for (std::size_t i = 0; i < n; i += step, ++used) {
    b.tree->Knn(t.Apply(a.samples[i].position).cast<float>(), 1, nb, static_cast<float>(cap));
    sum += nb.empty() ? cap : std::sqrt(static_cast<double>(nb[0].second));
  }
  return used > 0 ? sum / static_cast<double>(used) : cap;
}

bool Comparable(const Segment& a, const Segment& b, double ratio, double tol) {
  auto within = [&](double x, double y) { return std::max(x, y) <= ratio * std::min(x, y); };
  return within(static_cast<double>(a.cells), static_cast<double>(b.cells)) && within(a.spread[0] + tol, b.spread[0] + tol) &&
         within(a.spread[1] + tol, b.spread[1] + tol);
}

// a (the representative) aligned onto b.
StatusOr<Match> MatchSegments(const Segment& a, const Segment& b, double tol, const SegmentCopiesOptions& o) {
  Match best;
  if (a.samples.size() < 12 || b.samples.size() < 12) return best;
  const double cap = std::max(0.5 * a.spread.norm(), 4 * tol);
  const std::vector<Eigen::Matrix3d> rotations = InitialRotations(a, b, o.spin_steps);
  std::vector<double> rank(rotations.size());
  tbb::parallel_for(std::size_t{0}, rotations.size(), [&](std::size_t k) {
    const RigidTransform t = RigidTransform::Orthonormalized(rotations[k], b.centroid - rotations[k] * a.centroid);
    rank[k] = RankDistance(a, b, t, cap);
  });
  std::vector<std::size_t> order(rotations.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return rank[x] < rank[y]; });
  order.resize(std::min<std::size_t>(order.size(), static_cast<std::size_t>(o.refine_candidates)));
  std::vector<Match> tried(order.size());
  std::vector<Status> errors(order.size(), Status::Ok());
  tbb::parallel_for(std::size_t{0}, order.size(), [&](std::size_t k) {
    const Eigen::Matrix3d& r = rotations[order[k]];
    RigidTransform t = RigidTransform::Orthonormalized(r, b.centroid - r * a.centroid);
    auto coarse = AlignOnScan(b.sub, *b.tree, a.samples, t,
                              {.iterations = kCoarseIterations, .reach = cap, .max_normal_angle_deg = 60, .min_pairs = 12});
    if (!coarse.ok()) return void(errors[k] = coarse.status());
    if (!coarse->has_value()) return;
    t = **coarse;
    auto fine = AlignOnScan(b.sub, *b.tree, a.samples, t,
                            {.iterations = kFineIterations, .reach = 3 * tol, .max_normal_angle_deg = 30, .min_pairs = 12});
    if (!fine.ok()) return void(errors[k] = fine.status());
    if (fine->has_value()) t = **fine;
    tried[k] = {true, t, Cover(a.samples, t, *b.tree, tol), Cover(b.samples, t.Inverse(), *a.tree, tol)};
  });
  for (const Status& e : errors) SYMSCAN_RETURN_IF_ERROR(e);
  for (const Match& m : tried)
    if (m.found && (!best.found || m.Worse() > best.Worse())) best = m;
  return best;
}

// Mesh segments: each piece whole, except a piece that is an assembly on a support plane (a
// plate with its glyphs in one piece): when the piece's points off the support planes fall
// apart into two or more segments of min_segment_points, those are its segments.
std::vector<std::vector<std::uint32_t>> PieceSegments(const PointCells& cells, const std::vector<char>& free,
                                                      const std::vector<char>& on_support,
                                                      std::span<const std::int32_t> parts,
                                                      const SegmentCopiesOptions& o) {
  std::vector<char> off(free.size());
  for (std::size_t p = 0; p < free.size(); ++p) off[p] = free[p] && !on_support[p];
  std::vector<std::vector<std::uint32_t>> apart = SplitSegmentsByPart(cells, off, parts, o.link_cells);
  std::unordered_map<std::int32_t, int> pieces;  // piece -> its segments of min_segment_points off support
  for (const auto& seg : apart)
    if (seg.size() >= o.min_segment_points) ++pieces[parts[seg.front()]];
  auto assembly = [&](std::int32_t k) { const auto it = pieces.find(k); return it != pieces.end() && it->second >= 2; };
  std::vector<std::vector<std::uint32_t>> out;
  for (auto& seg : apart)
    if (assembly(parts[seg.front()])) out.push_back(std::move(seg));
  // Pieces below min_segment_points are left to the outer loop: segmented as a scan is, a
  // house's small fittings join into blobs that pair with each other and take the points the
  // outer loop pairs as elements (docs/stages/segment-copies.md).
  std::vector<char> whole(free.size());
  for (std::size_t p = 0; p < free.size(); ++p) whole[p] = free[p] && parts[p] >= 0 && !assembly(parts[p]);
  for (auto& seg : SplitSegmentsByPart(cells, whole, parts, o.link_cells)) out.push_back(std::move(seg));
  return out;
}

bool Accepted(const Match& m, double min_cover, const SegmentCopiesOptions& o) {
  return m.found && m.Worse() >= min_cover && std::max(m.forward, m.backward) >= o.min_best_cover;
}

std::vector<std::unique_ptr<Segment>> BuildSegments(const PointCloud& cloud, const PointCells& cells,
                                                    std::vector<std::vector<std::uint32_t>> split) {
  std::vector<std::unique_ptr<Segment>> segments(split.size());
  tbb::parallel_for(std::size_t{0}, split.size(), [&](std::size_t k) {
    segments[k] = std::make_unique<Segment>();
    segments[k]->points = std::move(split[k]);
    std::vector<std::int32_t> seen;
    for (std::uint32_t p : segments[k]->points) seen.push_back(cells.cell_of[p]);
    std::sort(seen.begin(), seen.end());
    segments[k]->cells = static_cast<std::size_t>(std::unique(seen.begin(), seen.end()) - seen.begin());
    Describe(cloud, cells.size, *segments[k]);
  });
  return segments;
}

// Representatives (segment indices) and, per representative, the segments that joined it.
struct Grouping {
  std::vector<std::size_t> reps;
  std::vector<std::vector<std::pair<std::size_t, Match>>> members;
  std::vector<char> joined;  // per representative: it joined another group in the second pass
  bool Alone(std::size_t r) const { return members[r].empty() && !joined[r]; }
};

// The two grouping passes over `segments`, largest area first (a representative is the
// best-seen copy more often than not).
StatusOr<Grouping> GroupSegments(const std::vector<std::unique_ptr<Segment>>& segments, double tol,
                                 const SegmentCopiesOptions& options, SegmentCopiesStats& stats, Progress& progress) {
  std::vector<std::size_t> order(segments.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return segments[a]->cells > segments[b]->cells; });
  Grouping g;
  std::vector<std::size_t>& reps = g.reps;
  auto& members = g.members;
  // The representative `s` matches best among `candidates` (indices into reps), or -1.
  auto best_of = [&](const Segment& s, std::size_t si, const std::vector<std::size_t>& candidates, double min_cover,
                     Match& best) -> StatusOr<int> {
    int best_rep = -1;
    for (std::size_t r : candidates) {
      const Segment& rep = *segments[reps[r]];
      if (!Comparable(rep, s, options.max_size_ratio, tol)) continue;
      SYMSCAN_ASSIGN_OR_RETURN(const Match m, MatchSegments(rep, s, tol, options));
      ++stats.comparisons;
      const bool ok = Accepted(m, min_cover, options);
      spdlog::trace("segments: {} ({} points) onto {} ({} points): cover {:.2f} / {:.2f}{}", reps[r], rep.points.size(), si,
                    s.points.size(), m.forward, m.backward, ok ? " (match)" : "");
      if (ok && (best_rep < 0 || m.Worse() > best.Worse())) best_rep = static_cast<int>(r), best = m;
    }
    return best_rep;
  };
  // First pass: copies that cover each other to strict_cover both ways, so that two element
  // types sharing most of their shape (glyphs that differ by a notch) start groups of their own.
  for (std::size_t done = 0; done < order.size(); ++done) {
    if (progress.was_interrupted()) return CancelledError("FindSegmentCopies: cancelled");
    std::vector<std::size_t> all(reps.size());
    std::iota(all.begin(), all.end(), std::size_t{0});
    Match best;
    SYMSCAN_ASSIGN_OR_RETURN(const int r, best_of(*segments[order[done]], order[done], all, options.strict_cover, best));
    if (r < 0) {
      reps.push_back(order[done]);
      members.emplace_back();
      g.joined.push_back(0);
      continue;
    }
    members[static_cast<std::size_t>(r)].emplace_back(order[done], best);
    ++stats.matched;
  }
  // Second pass: a segment left alone joins the group it matches at min_cover (a copy the
  // scanner saw from another side shares less with the representative).
  std::vector<std::size_t> groups;
  for (std::size_t r = 0; r < reps.size(); ++r)
    if (!members[r].empty()) groups.push_back(r);
  for (std::size_t r = 0; r < reps.size() && !groups.empty(); ++r) {
    if (!members[r].empty() || options.strict_cover <= options.min_cover) continue;
    if (progress.was_interrupted()) return CancelledError("FindSegmentCopies: cancelled");
    Match best;
    SYMSCAN_ASSIGN_OR_RETURN(const int gi, best_of(*segments[reps[r]], reps[r], groups, options.min_cover, best));
    if (gi < 0) continue;
    members[static_cast<std::size_t>(gi)].emplace_back(reps[r], best);
    g.joined[r] = 1;
    ++stats.matched;
  }
  return g;
}

void AppendGroups(const std::vector<std::unique_ptr<Segment>>& segments, const Grouping& g, std::vector<SegmentCopyGroup>& out) {
  for (std::size_t r = 0; r < g.reps.size(); ++r) {
    if (g.members[r].empty()) continue;
    SegmentCopyGroup group;
    group.urshape_points = segments[g.reps[r]]->points;
    for (const auto& [k, m] : g.members[r])
      group.copies.push_back({segments[k]->points, m.transform, m.forward, m.backward});
    out.push_back(std::move(group));
  }
}

}  // namespace

Status SegmentCopiesOptions::Validate() const {
  SYMSCAN_RETURN_IF_ERROR(support.Validate());
  SYMSCAN_RETURN_IF_ERROR(concave.Validate());
  SYMSCAN_RETURN_IF_ERROR(CheckRange("SegmentCopiesOptions.link_cells", link_cells, 1, 4));
  if (min_segment_points < 10) return InvalidArgumentError("SegmentCopiesOptions.min_segment_points must be >= 10");
  if (min_group_points < 1) return InvalidArgumentError("SegmentCopiesOptions.min_group_points must be >= 1");
  if (max_segments < 2) return InvalidArgumentError("SegmentCopiesOptions.max_segments must be >= 2");
  if (!(max_size_ratio > 1) || !std::isfinite(max_size_ratio))
    return InvalidArgumentError("SegmentCopiesOptions.max_size_ratio must be > 1");
  SYMSCAN_RETURN_IF_ERROR(CheckRange("SegmentCopiesOptions.spin_steps", spin_steps, 1, 72));
  SYMSCAN_RETURN_IF_ERROR(CheckRange("SegmentCopiesOptions.refine_candidates", refine_candidates, 1, 16));
  if (!(tolerance_res > 0) || !std::isfinite(tolerance_res))
    return InvalidArgumentError("SegmentCopiesOptions.tolerance_res must be > 0");
  if (!(tolerance_noise >= 0) || !std::isfinite(tolerance_noise))
    return InvalidArgumentError("SegmentCopiesOptions.tolerance_noise must be >= 0");
  if (!(min_cover > 0 && min_cover <= 1)) return InvalidArgumentError("SegmentCopiesOptions.min_cover must be in (0, 1]");
  if (!(strict_cover > 0 && strict_cover <= 1))
    return InvalidArgumentError("SegmentCopiesOptions.strict_cover must be in (0, 1]");
  if (!(min_best_cover > 0 && min_best_cover <= 1))
    return InvalidArgumentError("SegmentCopiesOptions.min_best_cover must be in (0, 1]");
  return Status::Ok();
}

StatusOr<SegmentCopies> FindSegmentCopies(const PointCloud& cloud, const std::vector<std::int32_t>& claimed,
                                          std::span<const std::int32_t> parts, double epsilon_res, double noise, const SegmentCopiesOptions& options,
                                          Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!(epsilon_res > 0) || !std::isfinite(epsilon_res)) return InvalidArgumentError("FindSegmentCopies: epsilon_res must be > 0");
  if (!claimed.empty() && claimed.size() != cloud.size())
    return InvalidArgumentError("FindSegmentCopies: claimed must have one entry per scan point");
  if (!parts.empty() && parts.size() != cloud.size())
    return InvalidArgumentError("FindSegmentCopies: parts must have one entry per scan point");
  if (!cloud.has_normals()) return FailedPreconditionError("FindSegmentCopies: the scan has no normals");
  SegmentCopies out;
  if (cloud.empty()) return out;
  const double cell = options.support.cell_res * epsilon_res;
  const PointCells cells = BuildPointCells(cloud.positions, cell);
  SYMSCAN_ASSIGN_OR_RETURN(SupportPlanes support,
                           FindSupportPlanes(cloud, cells, epsilon_res, noise, options.support, progress));
  out.stats.support_planes = support.planes.size();
  out.stats.support_points = support.support_points;
  out.stats.planar_regions = support.regions;
  std::vector<char> free(cloud.size());
  for (std::size_t p = 0; p < cloud.size(); ++p) free[p] = claimed.empty() || claimed[p] < 0;
  std::vector<std::vector<std::uint32_t>> split;
  if (options.split_mesh_parts && !parts.empty()) {
    split = PieceSegments(cells, free, support.on_support, parts, options);
  } else {
    for (std::size_t p = 0; p < cloud.size(); ++p) free[p] = free[p] && !support.on_support[p];
    split = SplitSegments(cells, free, options.link_cells);
  }
  std::erase_if(split, [&](const auto& s) { return s.size() < options.min_segment_points; });
  std::stable_sort(split.begin(), split.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  if (split.size() > options.max_segments) split.resize(options.max_segments);
  const double tol = options.tolerance_res * epsilon_res + options.tolerance_noise * std::max(0.0, noise);
  std::vector<std::unique_ptr<Segment>> segments = BuildSegments(cloud, cells, std::move(split));
  out.stats.segments = segments.size();
  SYMSCAN_ASSIGN_OR_RETURN(const Grouping whole, GroupSegments(segments, tol, options, out.stats, progress));
  AppendGroups(segments, whole, out.groups);
  if (!options.split_concave) {
    out.on_support = std::move(support.on_support);
    return out;
  }
  // Segments that matched nothing whole, cut at their concave creases: copies that touch each
  // other or their body are compared part by part.
  std::vector<std::vector<std::uint32_t>> parts_of_lone;
  for (std::size_t r = 0; r < whole.reps.size(); ++r) {
    if (!whole.Alone(r)) continue;
    if (progress.was_interrupted()) return CancelledError("FindSegmentCopies: cancelled");
    auto cut = SplitAtConcaveCreases(cloud, segments[whole.reps[r]]->points, options.link_cells * cells.size, epsilon_res, options.concave);
    std::erase_if(cut, [&](const auto& s) { return s.size() < options.min_segment_points; });
    if (cut.size() < 2) continue;
    ++out.stats.split_segments;
    for (auto& c : cut) parts_of_lone.push_back(std::move(c));
  }
  std::stable_sort(parts_of_lone.begin(), parts_of_lone.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  if (parts_of_lone.size() > options.max_segments) parts_of_lone.resize(options.max_segments);
  out.stats.concave_parts = parts_of_lone.size();
  if (parts_of_lone.size() >= 2) {
    std::vector<std::unique_ptr<Segment>> parts = BuildSegments(cloud, cells, std::move(parts_of_lone));
    SYMSCAN_ASSIGN_OR_RETURN(const Grouping by_part, GroupSegments(parts, tol, options, out.stats, progress));
    AppendGroups(parts, by_part, out.groups);
  }
  out.on_support = std::move(support.on_support);
  return out;
}

}  // namespace symscan
