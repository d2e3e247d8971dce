// PoissonDiscSubsample: a subset of points no two of which are closer than `radius`, and
// maximal (every dropped point lies within `radius` of a kept one). Greedy dart throwing in a
// seeded random order over a hash grid; O(n). Thesis 3.1 and 4.2.1 (seeds at radius eps_feat).
// The grid's cells are 2r wide (8 looked up per point, not 27), one cache line each, fetched
// ahead of the random visits: the same subset as the plain 27-cell greedy
// (tests/support/reference_poisson_disc.h; symscan-bench poisson compares the two).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "engine/core/progress.h"
#include "engine/core/status.h"

namespace symscan {

struct PoissonDiscOptions {
  double radius = 0;        // minimum distance between kept points (input units); > 0
  std::uint64_t seed = 1;   // visiting order
  Status Validate() const;
};

// Indices of the kept points, ascending.
StatusOr<std::vector<std::uint32_t>> PoissonDiscSubsample(const std::vector<Eigen::Vector3f>& points,
                                                          const PoissonDiscOptions& options,
                                                          Progress& progress = NullProgress());

}  // namespace symscan
