// KeepFeatureEvidence: the feature-evidence rule of geometric validation (beyond the thesis;
// ValidationOptions::min_feature_voxels, min_feature_support, min_feature_constraint).
//
// Flat geometry matches flat geometry under any in-plane motion, so only the urshape's
// non-flat voxels are evidence. Without enough of them, or when they do not pin the transform
// (TransformConstraint), the symmetry is dropped: every count and label of `out` is cleared.
// An instance that agreed at fewer than min_feature_support of them (`feature_support`, one
// count per instance) is dropped and its points freed. Sets out.dropped_for_evidence.
#pragma once

#include <cstddef>
#include <vector>

#include "engine/symmetry/geometric_validation.h"

namespace symscan {

void KeepFeatureEvidence(const PointCloud& cloud, const std::vector<std::size_t>& feature_support, double epsilon_res,
                         const ValidationOptions& options, ValidatedSymmetry& out);

}  // namespace symscan
