#include "engine/preprocess/estimate_sampling.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <tbb/parallel_for.h>

namespace symscan {

Status SamplingEstimateOptions::Validate() const {
  if (max_samples < 1) return InvalidArgumentError("SamplingEstimateOptions.max_samples must be >= 1");
  if (k_neighbors < 6 || k_neighbors > 1000) return InvalidArgumentError("SamplingEstimateOptions.k_neighbors must be in [6, 1000]");
  return Status::Ok();
}

StatusOr<SamplingEstimate> EstimateSampling(const PointCloud& cloud, const KdTree& tree,
                                            const SamplingEstimateOptions& options) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  const std::size_t n = cloud.size();
  if (n < static_cast<std::size_t>(options.k_neighbors)) {
    return FailedPreconditionError("EstimateSampling: the cloud has " + std::to_string(n) + " points, at least " +
                                   std::to_string(options.k_neighbors) + " are needed");
  }
  std::vector<std::uint32_t> ids;
  if (n <= options.max_samples) {
    ids.resize(n);
    std::iota(ids.begin(), ids.end(), 0u);
  } else {
    std::mt19937_64 rng(options.seed);
    std::uniform_int_distribution<std::uint32_t> pick(0, static_cast<std::uint32_t>(n - 1));
    ids.resize(options.max_samples);
    for (auto& i : ids) i = pick(rng);
  }
  std::vector<double> spacing(ids.size(), -1.0), noise(ids.size(), -1.0), density(ids.size(), -1.0);
  const int k = options.k_neighbors;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ids.size(), 256), [&](const tbb::blocked_range<std::size_t>& range) {
    std::vector<Neighbor> nb;
    for (std::size_t s = range.begin(); s != range.end(); ++s) {
      const Eigen::Vector3f& p = cloud.positions[ids[s]];
      tree.Knn(p, static_cast<std::size_t>(k), nb);
      if (nb.size() < 6) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const auto& [j, d] : nb) mean += cloud.positions[j].cast<double>();
      mean /= static_cast<double>(nb.size());
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (const auto& [j, d] : nb) {
        const Eigen::Vector3d q = cloud.positions[j].cast<double>() - mean;
        cov += q * q.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
      es.computeDirect(cov);
      const Eigen::Vector3d normal = es.eigenvectors().col(0);
      const double dof = static_cast<double>(nb.size()) - 3.0;
      noise[s] = std::sqrt(std::max(0.0, es.eigenvalues()(0)) / dof);
      double best = 1e300, far = 0;
      int others = 0;
      for (const auto& [j, d] : nb) {
        if (j == ids[s]) continue;
        Eigen::Vector3d v = (cloud.positions[j] - p).cast<double>();
        v -= normal * normal.dot(v);
        const double t = v.norm();
        ++others;
        far = std::max(far, t);
        if (t > 0.0) best = std::min(best, t);
      }
      if (best < 1e300) spacing[s] = best;
      // The m-th neighbour's disc: E[(m - 1) / (pi r_m^2)] = density for a Poisson sampling.
      if (others >= 3 && far > 0) density[s] = std::sqrt(M_PI * far * far / (others - 1));
    }
  });
  auto median = [](std::vector<double>& v) {
    v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return x < 0; }), v.end());
    if (v.empty()) return -1.0;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  SamplingEstimate out;
  out.samples_used = ids.size();
  {
    // Area-weighted median: a point sampled from a sparse region stands for more surface
    // (weight ~ spacing^2), so scanner density fall-off does not pull the estimate toward the
    // densest patch near the scanner.
    std::vector<std::pair<double, double>> sw;
    for (double x : spacing)
      if (x > 0) sw.emplace_back(x, x * x);
    std::sort(sw.begin(), sw.end());
    double total = 0;
    for (const auto& [x, w] : sw) total += w;
    double acc = 0;
    for (const auto& [x, w] : sw) {
      acc += w;
      if (acc >= 0.5 * total) {
        out.spacing_area_weighted = x;
        break;
      }
    }
  }
  out.spacing = median(spacing);
  out.spacing_density = median(density);
  const double m = median(noise);
  if (out.spacing <= 0 || m < 0) {
    return FailedPreconditionError("EstimateSampling: all points coincide; no spacing can be measured");
  }
  // The median of sqrt(chi^2_nu / nu) is below 1; Wilson-Hilferty gives its value.
  const double nu = static_cast<double>(k) - 3.0;
  const double median_factor = std::sqrt(std::pow(1.0 - 2.0 / (9.0 * nu), 3.0));
  out.noise = m / median_factor;
  return out;
}

StatusOr<SpacingStatistic> ParseSpacingStatistic(const std::string& name) {
  for (SpacingStatistic s : {SpacingStatistic::kAuto, SpacingStatistic::kMedian, SpacingStatistic::kAreaWeightedMedian,
                             SpacingStatistic::kDensity})
    if (name == SpacingStatisticName(s)) return s;
  return InvalidArgumentError("must be 'auto', 'median', 'area-weighted' or 'density', got '" + name + "'");
}

const char* SpacingStatisticName(SpacingStatistic statistic) {
  switch (statistic) {
    case SpacingStatistic::kAuto: return "auto";
    case SpacingStatistic::kMedian: return "median";
    case SpacingStatistic::kAreaWeightedMedian: return "area-weighted";
    case SpacingStatistic::kDensity: return "density";
  }
  return "auto";
}

StatusOr<EpsilonResChoice> ChooseEpsilonRes(const SamplingEstimate& estimate, std::optional<double> user_value,
                                            SpacingStatistic statistic) {
  EpsilonResChoice c;
  std::ostringstream s;
  s.precision(6);
  if (user_value) {
    if (!(*user_value > 0) || !std::isfinite(*user_value)) {
      return InvalidArgumentError("epsilon_res must be a positive finite length, got " + std::to_string(*user_value));
    }
    c.value = *user_value;
    c.estimated = false;
    s << "user-supplied (estimates were spacing=" << estimate.spacing << ", noise=" << estimate.noise << ")";
  } else {
    const double regularity = estimate.spacing_density > 0 ? estimate.spacing / estimate.spacing_density : 1.0;
    const bool area = statistic == SpacingStatistic::kAreaWeightedMedian && estimate.spacing_area_weighted > 0;
    const bool dens = estimate.spacing_density > 0 && (statistic == SpacingStatistic::kDensity ||
                                                       (statistic == SpacingStatistic::kAuto && regularity < kAutoRegularity));
    if (statistic == SpacingStatistic::kAuto) {
      s << "auto (regularity " << regularity << (dens ? " < " : " >= ") << kAutoRegularity << "): ";
    }
    const double sp = area ? estimate.spacing_area_weighted : dens ? estimate.spacing_density : estimate.spacing;
    c.value = std::max(sp, estimate.noise);
    s << "max(spacing=" << sp << (area ? " (area-weighted median)" : dens ? " (density)" : " (median)") << ", noise=" << estimate.noise
      << ") = " << (sp >= estimate.noise ? "spacing" : "noise");
  }
  c.derivation = s.str();
  return c;
}

}  // namespace symscan
