// ReconstructBySymmetry (thesis 4.6): every instance's points are mapped into the urshape;
// points that fewer than `min_cooccurrence` of the instances support (a point of theirs within
// `support_radius`) are outliers; the rest are smoothed by quadratic MLS and mapped back into
// every instance. Holes fill and density equalises. Points outside every symmetry are kept.
#pragma once

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/symmetry/detect_symmetries.h"

namespace symscan {

struct ReconstructionOptions {
  double min_cooccurrence = 0.3;   // thesis 4.6: outliers show up in < 30 % of the instances; [0, 1]
  double support_radius_res = 1.0; // co-occurrence sphere in eps_res; > 0
  double mls_sigma_res = 2.0;      // MLS smoothing sigma in eps_res; > 0
  Status Validate() const;
};

StatusOr<PointCloud> ReconstructBySymmetry(const PointCloud& cloud, const SymmetryDetection& detection,
                                           double epsilon_res, const ReconstructionOptions& options = {},
                                           Progress& progress = NullProgress());

}  // namespace symscan
