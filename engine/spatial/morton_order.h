// MortonOrder: a permutation of points along a Z-order (Morton) curve over a grid of
// `cell` size. Processing and storing points in this order keeps spatial neighbours close in
// memory, which makes k-d tree queries from consecutive points hit the cache
// (docs/stages/preprocessing.md).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace symscan {

// Indices into `points` in Morton order; `cell` > 0 (input units).
std::vector<std::uint32_t> MortonOrder(const std::vector<Eigen::Vector3f>& points, double cell);

}  // namespace symscan
