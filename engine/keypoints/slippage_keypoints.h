// DetectSlippageKeypoints: multi-scale slippage keypoints (thesis 3.1 and 3.1.1).
//
// A keypoint sits where a surface patch is not slippable under any infinitesimal rigid motion:
// its response is lambda_min / lambda_max of the windowed slippage Hessian (eq. 2.1, the
// region normalised to a unit box), 0 on planes, cylinders, spheres and straight edges, high at
// corners and other well-constrained spots. Per scale sigma_i = sigma_0 F^i the points are
// Poisson-disc subsampled, their normals Gaussian-smoothed at 1.25 sigma_i (band-limiting the
// normals to the scale, Fig. 3.2), and the response computed in a Gaussian window sigma_i
// truncated at 2 sigma_i. Candidates are the local maxima of each scale's spatially filtered
// response; a mean shift in scale space (Gaussian spatial kernel of the level's spacing,
// Gaussian of 0.5 levels in scale) moves each to its maximum at a continuous position and
// scale; diverging candidates are dropped, then maxima whose curvature of the response (finite
// differences) is below H_min (they would not be found again under noise), then doublets.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"

namespace symscan {

struct SlippageKeypointOptions {
  double sigma0_spacings = 4;      // sigma_0 in median sample spacings; >= 1
  double scale_factor = 1.41421356;  // F; (1, 4]
  int scales = 6;                  // levels; [1, 16]
  double normal_smoothing = 1.25;  // sigma_smooth / sigma (thesis 3.1.1); [0, 4]; 0 = none
  // Beyond the thesis: the smoothing is bilateral (SmoothNormals): neighbours whose normal is
  // more than this far off are not averaged, so noise is band-limited but a crease is not
  // rounded into a sphere patch that rotations slip on. (0, 90]; 90 = the thesis' plain Gaussian.
  double smoothing_max_angle_deg = 30;
  double subsample_sigmas = 0.5;   // a level's Poisson-disc radius / sigma_i; (0, 2]
  double scale_window = 0.5;       // std. dev. of the scale kernel, in levels (thesis); (0, 2]
  // Maxima with a lower response are slippable somewhere: planes, spheres and cylinders stay
  // below 0.001, even with noise of 0.3 spacings; the corners of a box reach 0.05-0.09. [0, 1)
  double min_response = 0.01;
  // Curvature of the response at a maximum, as the relative drop one level spacing away
  // (2 f(x) - f(x + h t) - f(x - h t)) / (2 f(x)), averaged over two tangent directions; below
  // this the maximum is too flat to be found again under noise (H_min). [0, 1)
  double h_min = 0.02;
  int max_iterations = 50;         // mean-shift steps per candidate; >= 1
  std::uint64_t seed = 1;          // the subsampling order
  Status Validate() const;
};

struct Keypoint {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // relative to the cloud's origin
  float scale = 0;     // sigma at the keypoint's (continuous) scale, input units
  float level = 0;     // the continuous scale level: scale = sigma_0 F^level
  float response = 0;  // the filtered lambda_min / lambda_max at the keypoint, in [0, 1]
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();     // smoothed normal at its scale
};

struct KeypointResult {
  std::vector<Keypoint> keypoints;  // by descending response
  double spacing = 0;               // median sample spacing (input units)
  std::vector<double> sigmas;       // per level
  std::vector<std::size_t> level_points;
  std::size_t candidates = 0;       // per-level maxima before the mean shift
  std::size_t dropped_diverging = 0;  // did not settle, or left four spacings around its start
  std::size_t dropped_weak = 0;       // settled below min_response
  std::size_t dropped_flat = 0;       // below H_min
  std::size_t dropped_doublets = 0;   // next to a stronger maximum
  double max_response = 0;          // highest response seen at any level point
  std::string why_none;             // set when there are no keypoints: the reason
};

// `cloud` needs >= 50 points; normals are estimated (and oriented) when it has none.
// INVALID_ARGUMENT for bad options or too few points; CANCELLED when `progress` is stopped.
// Deterministic for a given seed, at any thread count.
StatusOr<KeypointResult> DetectSlippageKeypoints(const PointCloud& cloud, const SlippageKeypointOptions& options,
                                                 Progress& progress = NullProgress());

}  // namespace symscan
