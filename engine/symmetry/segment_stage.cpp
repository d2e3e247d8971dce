// DetectSymmetries' segment stage (beyond the thesis): groups of matching segments
// (FindSegmentCopies, segment_copies.h) become symmetries before the outer loop runs, with the
// representative segment as the urshape and each other segment as an instance under its map.
// A user looking at a plate of glyph copies expects one symmetry per glyph type with the whole
// glyph as its urshape; the outer loop, growing from line bases, finds what recurs at every
// corner first. The outer loop then works on what is left (partial symmetries inside and
// between the elements, the elements the segmentation could not separate).
#include <algorithm>

#include <spdlog/spdlog.h>

#include "engine/spatial/sparse_voxel_grid.h"
#include "engine/symmetry/detection_state.h"

namespace symscan {

namespace {

std::size_t VoxelCount(const PointCloud& cloud, const std::vector<std::uint32_t>& points, double voxel) {
  SparseVoxelGrid grid(voxel, 0);
  for (std::uint32_t p : points) grid.Set(grid.IndexOf(cloud.positions[p].cast<double>()), 1);
  return grid.ActiveCount();
}

// The urshape point nearest the urshape's centroid: the symmetry's reference.
Eigen::Vector3d Reference(const PointCloud& cloud, const std::vector<std::uint32_t>& points) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (std::uint32_t p : points) c += cloud.positions[p].cast<double>();
  c /= static_cast<double>(points.size());
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d ref = c;
  for (std::uint32_t p : points) {
    const double d = (cloud.positions[p].cast<double>() - c).squaredNorm();
    if (d < best) best = d, ref = cloud.positions[p].cast<double>();
  }
  return ref;
}

SymmetryCandidate GroupCandidate(const DetectionState& s, const SegmentCopyGroup& g) {
  SymmetryCandidate c;
  c.lines.base0 = UINT32_MAX;
  c.reference = Reference(s.cloud, g.urshape_points);
  ValidatedSymmetry& v = c.validated;
  std::vector<std::pair<std::uint32_t, std::int32_t>> entries;
  v.instances.push_back(RigidTransform());
  v.instance_points.push_back(g.urshape_points.size());
  for (std::uint32_t p : g.urshape_points) entries.emplace_back(p, 0);
  for (const SegmentCopy& copy : g.copies) {
    const std::int32_t id = static_cast<std::int32_t>(v.instances.size());
    v.instances.push_back(copy.transform);
    v.instance_points.push_back(copy.points.size());
    for (std::uint32_t p : copy.points) entries.emplace_back(p, id);
  }
  v.point_instance = PointLabels(s.cloud.size(), std::move(entries));
  v.urshape_points = g.urshape_points;
  v.urshape_voxels = VoxelCount(s.cloud, g.urshape_points, s.voxel);
  v.score = SymmetryScore(v.urshape_voxels, v.instances.size(), s.options.validation);
  return c;
}

}  // namespace

Status RunSegmentStage(DetectionState& s) {
  const SegmentCopiesOptions& o = s.options.segments;
  if (!o.enabled) return Status::Ok();
  const auto t0 = std::chrono::steady_clock::now();
  auto found = FindSegmentCopies(s.cloud, s.out.point_symmetry, s.features.parts, s.features.epsilon_res, s.options.validation.noise, o,
                                 s.progress);
  if (!found.ok()) {
    if (found.status().code() != StatusCode::kFailedPrecondition) return found.status();
    spdlog::debug("detect: segment stage skipped: {}", found.status().message());
    return Status::Ok();
  }
  s.on_support = std::move(found->on_support);
  const SegmentCopiesStats& st = found->stats;
  s.out.funnel.segments += st.segments;
  s.out.funnel.segment_comparisons += st.comparisons;
  s.out.funnel.segments_cut += st.split_segments;
  s.out.funnel.concave_parts += st.concave_parts;
  std::size_t kept = 0;
  for (const SegmentCopyGroup& g : found->groups) {
    SymmetryCandidate c = GroupCandidate(s, g);
    if (CoveredPoints(c.validated) < o.min_group_points) continue;
    // A planar mesh piece that recurs is an element, not a support (two panels of a roof).
    for (std::uint32_t p : g.urshape_points) s.on_support[p] = 0;
    for (const SegmentCopy& copy : g.copies)
      for (std::uint32_t p : copy.points) s.on_support[p] = 0;
    const int id = static_cast<int>(s.out.symmetries.size());
    s.AddRelations(c, id);
    SYMSCAN_RETURN_IF_ERROR(s.Record(c, RefinementStats{}, id, SymmetrySource::kSegmentCopies));
    ++kept;
  }
  s.out.funnel.segment_groups += kept;
  s.VisitClaimedBases();
  s.out.segments_s += SecondsSince(t0);
  spdlog::debug("detect: segment stage: {} support planes ({} points), {} segments ({} cut at concave creases into {} "
                "parts), {} comparisons, {} matched, {} groups kept of {} in {:.2f} s", st.support_planes, st.support_points,
                st.segments, st.split_segments, st.concave_parts, st.comparisons, st.matched, kept, found->groups.size(),
                s.out.segments_s);
  return Status::Ok();
}

}  // namespace symscan
