// The plain greedy Poisson-disc subsample that engine/preprocess/poisson_disc_subsample.cpp
// speeds up: the same seeded visiting order, a std::unordered_map of r-wide cells and 27 cells
// looked up per point. The test oracle and the benchmark's baseline.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace symscan::testing {

// Indices of the kept points, ascending; radius > 0.
std::vector<std::uint32_t> ReferencePoissonDisc(const std::vector<Eigen::Vector3f>& points, double radius,
                                                std::uint64_t seed);

}  // namespace symscan::testing
