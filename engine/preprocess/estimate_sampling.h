// EstimateSampling: sample spacing and noise level of a scan (thesis 4.7.5 asks for
// "the sample spacing or the noise level, whatever is larger" as epsilon_res; the thesis
// sets it by hand, symscan estimates it) and ChooseEpsilonRes.
//
// Spacing: median over random sample points of the nearest-neighbour distance measured in the
// local PCA tangent plane (so normal-direction noise does not inflate it), also as an
// area-weighted median (beyond the thesis: robust to density fall-off; --spacing area-weighted),
// and from the local density (--spacing density): sqrt(pi r_m^2 / (m - 1)) with r_m the
// tangent-plane distance to the m-th of the k-1 neighbours, i.e. one over the square root of
// an unbiased density estimate. On a regular grid all three agree; on a random (Poisson-like)
// sampling the nearest-neighbour median is only ~0.47 of the mean spacing 1/sqrt(density),
// so the density statistic is the one that keeps eps_feat's window populated.
// Noise: median over sample points of the RMS residual of a PCA plane fit to k neighbours,
// corrected for the 3 fitted degrees of freedom and for the median's bias.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "engine/core/point_cloud.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

struct SamplingEstimateOptions {
  std::size_t max_samples = 20000;  // points examined (random subset); >= 1
  int k_neighbors = 16;             // neighbourhood for the plane fit; >= 6
  std::uint64_t seed = 1;           // subset selection
  Status Validate() const;
};

struct SamplingEstimate {
  double spacing = 0;  // median tangent-plane nearest-neighbour distance (input units)
  // The same distance, median weighted by the surface area each point stands for (spacing^2):
  // equals `spacing` on uniform samplings, larger where a scanner's density falls off.
  double spacing_area_weighted = 0;
  // Median of 1/sqrt(local density): the mean spacing, for grid and random samplings alike.
  double spacing_density = 0;
  double noise = 0;    // estimated std. dev. of normal-direction noise (input units)
  std::size_t samples_used = 0;
};

StatusOr<SamplingEstimate> EstimateSampling(const PointCloud& cloud, const KdTree& tree,
                                            const SamplingEstimateOptions& options = {});

// The resolution parameter epsilon_res and how it was obtained.
struct EpsilonResChoice {
  double value = 0;
  bool estimated = true;      // false when the user gave it
  std::string derivation;     // e.g. "max(spacing=0.0102, noise=0.0031) = spacing"
};

// Which spacing statistic epsilon_res uses.
enum class SpacingStatistic {
  kMedian,              // median nearest-neighbour distance (the and thesis' definition)
  kAreaWeightedMedian,  // for scans whose density falls off strongly with range
  kDensity,             // median of 1 / sqrt(local density); unbiased on random samplings
  // kMedian on structured samplings (grids, jittered grids, meshes), kDensity on unstructured
  // ones, told apart by the regularity ratio median NN distance / density spacing (about 0.47
  // for a random sampling, 0.85-1 for grids): below `kAutoRegularity`, kDensity.
  kAuto,
};
inline constexpr double kAutoRegularity = 0.7;
// "auto" | "median" | "area-weighted" | "density" (the CLI's --spacing-statistic, the API's
// parameters.spacing_statistic); anything else is INVALID_ARGUMENT naming the accepted values.
StatusOr<SpacingStatistic> ParseSpacingStatistic(const std::string& name);
const char* SpacingStatisticName(SpacingStatistic statistic);  // the name ParseSpacingStatistic reads

// epsilon_res = max(spacing statistic, noise) unless `user_value` is set (which must be > 0).
StatusOr<EpsilonResChoice> ChooseEpsilonRes(const SamplingEstimate& estimate, std::optional<double> user_value,
                                            SpacingStatistic statistic = SpacingStatistic::kMedian);

}  // namespace symscan
