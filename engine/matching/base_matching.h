// Base matching (thesis 4.3.1): descriptor comparison and the analytic alignment of two bases.
#pragma once

#include "engine/core/rigid_transform.h"
#include "engine/matching/bases.h"

namespace symscan {

struct BaseMatchOptions {
  // Descriptor threshold on curvatures (1/length): thesis 4.3.1 uses 0.1 / eps_feat. > 0.
  double curvature_tolerance = 0;
  // Angle tolerance when both lines are straight (radians); (0, pi/2].
  double angle_tolerance = 0.15;
  // Beyond the thesis: the largest difference of the line normals in the base frame
  // (BaseDescriptor::normal_a/b, unit vectors: 0.035 is 2 degrees). 0 = not compared, as in
  // the thesis (MLS normals at a crease are an average over both sides and vary with noise);
  // exact mesh lines have exact normals. [0, 2].
  double normal_tolerance = 0;
  Status Validate() const;
};

// True when the descriptors of `a` and `b` agree within the tolerances.
bool DescriptorsMatch(const BaseDescriptor& a, const BaseDescriptor& b, const BaseMatchOptions& options);

// The rigid transform mapping base `from` onto base `to`: frame onto frame, corner onto corner.
// A reflection when the frames' handedness differs (see ExtractBases).
RigidTransform AlignBases(const Base& from, const Base& to);

}  // namespace symscan
