// SplitAtConcaveCreases (beyond the thesis): cuts one segment of a scan into parts where its
// surface folds inward.
//
// Copies that touch each other or the body they belong to (a teapot's spout against its
// neighbour, a wheel on its truck, atoms on their bonds, a leg on its body) make one segment, and
// a segment matches no other whole. Where two parts of a solid meet, the surface has a concave
// crease; across a part's own surface it is convex or gently curved. Following the local
// convexity criterion of Stein et al. (LCCP, CVPR 2014) on the segment's points: each point is
// linked to its `neighbours` nearest within `radius`, and two linked points p, q with positions
// x and unit normals n (oriented outward) bend inward when
//   (n_p - n_q) . (x_q - x_p) / |x_q - x_p|  >  2 sin(min_bend_deg / 2),
// the chord between the two normals for a crease seen across it. Such links are cut. Normal
// estimation blurs a crease over a few spacings, so a point whose links bend inward on average
// by more than crease_curvature_res per eps_res is a crease point and links nowhere. With
// hysteresis (weak_crease_fraction < 1, off by default), a point above weak_crease_fraction of
// that which links to a crease point is one too (followed along the crease, which closes it
// where the scan saw it at a grazing angle).
// What stays connected is a part. Between neighbours a smooth surface bends by its spacing over its radius
// of curvature, far less than a crease, and a closed concave crease is needed to separate two
// parts, so a noisy normal here and there only removes a link among many. Both sides of a thin
// sheet face away from each other: convex, never cut.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/core/status.h"

namespace symscan {

struct ConcaveSplitOptions {
  double min_bend_deg = 20;  // (0, 180)
  int neighbours = 12;       // [2, 64]
  double crease_curvature_res = 0.05;  // > 0
  // Hysteresis: (0, 1]; 1 = none. At 0.5 the real-model scans gained (strict recall 0.443
  // against 0.410, precision 0.870 against 0.773), but building.ply's one mirror came out as two
  // symmetries (docs/stages/segment-copies.md).
  double weak_crease_fraction = 1.0;
  Status Validate() const;
};

// The parts of `points` (indices into `cloud`), each ascending, in order of their smallest
// point. `radius` > 0 (scan units): the farthest a link reaches (the segment's own linking
// distance, so the parts bridge the same scan gaps). `cloud` needs oriented normals.
// Deterministic.
std::vector<std::vector<std::uint32_t>> SplitAtConcaveCreases(const PointCloud& cloud, const std::vector<std::uint32_t>& points,
                                                              double radius, double epsilon_res, const ConcaveSplitOptions& options);

}  // namespace symscan
