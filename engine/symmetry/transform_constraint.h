// TransformConstraint: how firmly a piece of the scan pins down a rigid transform that maps it
// (thesis 2.2: slippage analysis). A piece that is slippable (a patch of wall or plate, a
// stretch of straight cornice) maps onto itself under a continuous family of motions, so a
// symmetry whose urshape or instance is such a piece says nothing about where that instance is:
// a plane matches a plane under any in-plane motion.
//
// The measure is lambda_1 / lambda_6 of the slippage matrix (eq. 2.1, unit-box normalised) of
// one point per occupied cell of a grid of `cell` (so each surface counts by its area, not by
// how densely the scanner sampled it: a window's reveals, seen at a grazing angle, hold few
// points): 0 for a slippable piece, up to about 1 for one that constrains every motion equally.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/core/point_cloud.h"

namespace symscan {

// `points`: indices into `cloud`, which must have normals; `cell` > 0 (input units). At most
// `max_samples` cells (an even stride of them) are analysed. Returns 0 for fewer than 6 cells.
double TransformConstraint(const PointCloud& cloud, const std::vector<std::uint32_t>& points, double cell,
                           std::size_t max_samples = 4096);

}  // namespace symscan
