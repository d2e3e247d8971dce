#include "engine/keypoints/slippage_keypoints.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "engine/analysis/slippage.h"
#include "engine/preprocess/estimate_normals.h"
#include "engine/preprocess/estimate_sampling.h"
#include "engine/preprocess/orient_normals.h"
#include "engine/preprocess/poisson_disc_subsample.h"
#include "engine/preprocess/smooth_normals.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {
namespace {

// One scale of the analysis.
struct Level {
  double sigma = 0;    // slippage window
  double spacing = 0;  // Poisson-disc radius of its points: the mean-shift kernel
  PointCloud points;   // positions and smoothed normals
  std::unique_ptr<KdTree> tree;
  std::vector<float> response;  // lambda_min / lambda_max per point
};

double Gauss(double d2, double sigma) { return std::exp(-d2 / (2 * sigma * sigma)); }

// The response field of level `l` filtered by the spatial kernel at `x`; 0 without points.
double FilteredAt(const Level& l, const Eigen::Vector3f& x, std::vector<Neighbor>& scratch) {
  l.tree->Radius(x, static_cast<float>(2 * l.spacing), scratch);
  double w = 0, f = 0;
  for (const auto& [j, d2] : scratch) {
    const double g = Gauss(d2, l.spacing);
    w += g;
    f += g * l.response[j];
  }
  return w > 0 ? f / w : 0;
}

// The scale-space field at (x, s): the filtered responses of the levels next to s, weighted by
// the scale kernel.
double FieldAt(const std::vector<Level>& levels, const Eigen::Vector3f& x, double s, double scale_window,
               std::vector<Neighbor>& scratch) {
  double w = 0, f = 0;
  for (int l = std::max(0, static_cast<int>(std::floor(s)) - 1); l <= std::min<int>(levels.size() - 1, std::ceil(s) + 1); ++l) {
    const double g = Gauss((s - l) * (s - l), scale_window);
    w += g;
    f += g * FilteredAt(levels[l], x, scratch);
  }
  return w > 0 ? f / w : 0;
}

struct Candidate {
  Eigen::Vector3f x;
  double s;
};

struct Found {
  Eigen::Vector3f x;
  double s = 0;
  double f = 0;
  bool diverged = false;
  bool keep = false;
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
};

// Level i: Poisson-disc subsample, normals smoothed at the level's scale, the response. Built in
// place: its tree refers to its points.
Status BuildLevel(const PointCloud& base, double spacing, int i, const SlippageKeypointOptions& o, Level& l) {
  l.sigma = o.sigma0_spacings * spacing * std::pow(o.scale_factor, i);
  l.spacing = std::max(spacing, o.subsample_sigmas * l.sigma);
  PoissonDiscOptions po;
  po.radius = l.spacing;
  po.seed = o.seed + 977 * static_cast<std::uint64_t>(i);
  SYMSCAN_ASSIGN_OR_RETURN(std::vector<std::uint32_t> keep, PoissonDiscSubsample(base.positions, po));
  for (std::uint32_t k : keep) {
    l.points.positions.push_back(base.positions[k]);
    l.points.normals.push_back(base.normals[k]);
  }
  if (o.normal_smoothing > 0) {
    NormalSmoothingOptions so;
    so.sigma = o.normal_smoothing * l.sigma;
    so.max_neighbors = 256;
    so.max_angle_deg = o.smoothing_max_angle_deg;
    l.tree = std::make_unique<KdTree>(l.points.positions);
    SYMSCAN_ASSIGN_OR_RETURN(l.points.normals, SmoothNormals(l.points, *l.tree, so));
  } else {
    l.tree = std::make_unique<KdTree>(l.points.positions);
  }
  l.response.assign(l.points.size(), 0.f);
  const std::size_t n = l.points.size();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Neighbor> nb;
    for (std::size_t p = r.begin(); p != r.end(); ++p) {
      const Eigen::Vector3d c = l.points.positions[p].cast<double>();
      l.tree->Radius(l.points.positions[p], static_cast<float>(2 * l.sigma), nb);
      if (nb.size() < 6) continue;
      const SlippageAnalysis a = AnalyzeSlippageNeighbors(l.points.positions, l.points.normals, nb, c, l.sigma);
      l.response[p] = a.eigenvalues(5) > 0 ? static_cast<float>(a.eigenvalues(0) / a.eigenvalues(5)) : 0.f;
    }
  });
  return Status::Ok();
}

// Per level, the maxima of the spatially filtered response that reach min_response.
std::vector<Candidate> LevelMaxima(const std::vector<Level>& levels, const SlippageKeypointOptions& o) {
  std::vector<Candidate> candidates;
  for (int i = 0; i < o.scales; ++i) {
    const Level& l = levels[i];
    std::vector<float> filtered(l.points.size(), 0.f);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, l.points.size(), 512), [&](const tbb::blocked_range<std::size_t>& r) {
      std::vector<Neighbor> nb;
      for (std::size_t p = r.begin(); p != r.end(); ++p) filtered[p] = static_cast<float>(FilteredAt(l, l.points.positions[p], nb));
    });
    std::vector<Neighbor> nb;
    for (std::size_t p = 0; p < l.points.size(); ++p) {
      if (filtered[p] < o.min_response) continue;
      l.tree->Radius(l.points.positions[p], static_cast<float>(2 * l.spacing), nb);
      bool top = true;
      for (const auto& [j, d2] : nb)
        if (filtered[j] > filtered[p] || (filtered[j] == filtered[p] && j < p)) top = false;
      if (top) candidates.push_back({l.points.positions[p], static_cast<double>(i)});
    }
  }
  return candidates;
}

// From each candidate, the mean shift in scale space to its maximum; `keep` is false for those
// that diverged.
std::vector<Found> ShiftToMaxima(const std::vector<Candidate>& candidates, const std::vector<Level>& levels,
                                 const SlippageKeypointOptions& o) {
  std::vector<Found> found(candidates.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, candidates.size(), 8), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Neighbor> nb;
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      Eigen::Vector3d x = candidates[c].x.cast<double>();
      double s = candidates[c].s;
      const double h0 = levels[static_cast<int>(s)].spacing;
      bool converged = false;
      for (int it = 0; it < o.max_iterations; ++it) {
        Eigen::Vector3d sx = Eigen::Vector3d::Zero();
        double ss = 0, sw = 0;
        for (int l = std::max(0, static_cast<int>(std::floor(s)) - 1); l <= std::min<int>(o.scales - 1, std::ceil(s) + 1); ++l) {
          const Level& lv = levels[l];
          const double gs = Gauss((s - l) * (s - l), o.scale_window);
          lv.tree->Radius(x.cast<float>(), static_cast<float>(2 * lv.spacing), nb);
          for (const auto& [j, d2] : nb) {
            const double w = gs * Gauss(d2, lv.spacing) * lv.response[j];
            sx += w * lv.points.positions[j].cast<double>();
            ss += w * l;
            sw += w;
          }
        }
        if (sw <= 0) break;
        const Eigen::Vector3d nx = sx / sw;
        const double ns = ss / sw;
        const double h = levels[std::clamp(static_cast<int>(std::lround(ns)), 0, o.scales - 1)].spacing;
        const bool still = (nx - x).norm() < 0.01 * h && std::abs(ns - s) < 0.01;
        x = nx;
        s = ns;
        if (still) {
          converged = true;
          break;
        }
      }
      Found& f = found[c];
      f.x = x.cast<float>();
      f.s = s;
      // Diverging: wandered off the candidate's neighbourhood, or did not settle.
      const bool diverged = !converged || (x - candidates[c].x.cast<double>()).norm() > 4 * h0;
      f.diverged = diverged;
      if (!diverged) {
        f.f = FieldAt(levels, f.x, s, o.scale_window, nb);
        f.keep = f.f >= o.min_response && f.f > 0;
      }
    }
  });
  return found;
}

// Maxima reached from several candidates: the strongest stays. Returns the kept indices.
std::vector<std::size_t> DropDoublets(const std::vector<Found>& found, const std::vector<Level>& levels, int scales,
                                      std::size_t& doublets) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < found.size(); ++i)
    if (found[i].keep) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return found[a].f != found[b].f ? found[a].f > found[b].f : a < b;
  });
  std::vector<std::size_t> kept;
  for (std::size_t i : order) {
    const double h = levels[std::clamp(static_cast<int>(std::lround(found[i].s)), 0, scales - 1)].spacing;
    bool doublet = false;
    for (std::size_t k : kept)
      if ((found[k].x - found[i].x).norm() < 2 * h && std::abs(found[k].s - found[i].s) < 1.0) doublet = true;
    if (doublet) ++doublets;
    else kept.push_back(i);
  }
  return kept;
}
}  // namespace

Status SlippageKeypointOptions::Validate() const {
  if (!(sigma0_spacings >= 1)) return InvalidArgumentError("keypoints: sigma0 must be >= 1 spacing");
  if (!(scale_factor > 1 && scale_factor <= 4)) return InvalidArgumentError("keypoints: scale factor F must be in (1, 4]");
  if (scales < 1 || scales > 16) return InvalidArgumentError("keypoints: scales must be in [1, 16]");
  if (!(normal_smoothing >= 0 && normal_smoothing <= 4)) return InvalidArgumentError("keypoints: normal smoothing must be in [0, 4]");
  if (!(smoothing_max_angle_deg > 0 && smoothing_max_angle_deg <= 90))
    return InvalidArgumentError("keypoints: the smoothing's maximum angle must be in (0, 90] degrees");
  if (!(subsample_sigmas > 0 && subsample_sigmas <= 2)) return InvalidArgumentError("keypoints: subsample radius must be in (0, 2] sigma");
  if (!(scale_window > 0 && scale_window <= 2)) return InvalidArgumentError("keypoints: scale window must be in (0, 2] levels");
  if (!(min_response >= 0 && min_response < 1)) return InvalidArgumentError("keypoints: min response must be in [0, 1)");
  if (!(h_min >= 0 && h_min < 1)) return InvalidArgumentError("keypoints: H_min must be in [0, 1)");
  if (max_iterations < 1) return InvalidArgumentError("keypoints: max iterations must be >= 1");
  return Status::Ok();
}

StatusOr<KeypointResult> DetectSlippageKeypoints(const PointCloud& cloud, const SlippageKeypointOptions& o,
                                                 Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(o.Validate());
  if (cloud.size() < 50)
    return InvalidArgumentError("keypoints: " + std::to_string(cloud.size()) + " points; at least 50 are needed");
  KeypointResult out;
  progress.start("keypoint_scales");
  const KdTree tree(cloud.positions);
  SYMSCAN_ASSIGN_OR_RETURN(const SamplingEstimate sampling, EstimateSampling(cloud, tree));
  out.spacing = sampling.spacing;
  if (!(out.spacing > 0)) return InvalidArgumentError("keypoints: the sample spacing is 0 (every point at one place?)");
  PointCloud base;
  base.positions = cloud.positions;
  bool usable = cloud.has_normals();
  for (std::size_t i = 0; usable && i < cloud.size(); ++i) {
    const float n = cloud.normals[i].norm();
    usable = std::isfinite(n) && n > 0.5f;
  }
  if (usable) {
    base.normals = cloud.normals;
    for (auto& n : base.normals) n.normalize();
  } else {  // none, or zero / NaN ones in the file: estimate them
    NormalEstimationOptions no;
    no.sigma = 1.5 * out.spacing;
    SYMSCAN_ASSIGN_OR_RETURN(std::vector<Eigen::Vector3f> n, EstimateNormals(cloud, tree, no));
    SYMSCAN_ASSIGN_OR_RETURN(base.normals, OrientNormals(cloud, tree, std::move(n), NormalOrientationOptions{}));
  }

  // The levels: subsample, smooth the normals at the level's scale, respond.
  std::vector<Level> levels(o.scales);  // never resized: each tree refers to its level's points
  for (int i = 0; i < o.scales; ++i) {
    Level& l = levels[i];
    SYMSCAN_RETURN_IF_ERROR(BuildLevel(base, out.spacing, i, o, l));
    out.sigmas.push_back(l.sigma);
    out.level_points.push_back(l.points.size());
    for (float v : l.response) out.max_response = std::max(out.max_response, static_cast<double>(v));
    if (progress.was_interrupted(100 * (i + 1) / o.scales)) return CancelledError("keypoints: stopped");
  }
  progress.end();

  progress.start("keypoint_maxima");
  const std::vector<Candidate> candidates = LevelMaxima(levels, o);
  out.candidates = candidates.size();
  std::vector<Found> found = ShiftToMaxima(candidates, levels, o);
  for (const Found& f : found) {
    out.dropped_diverging += f.diverged;
    out.dropped_weak += !f.diverged && !f.keep;
  }
  // H_min before the doublets: a flat maximum must not suppress a sharp one next to it.
  std::vector<Neighbor> nb;
  for (Found& f : found) {
    if (!f.keep) continue;
    const Level& lv = levels[std::clamp(static_cast<int>(std::lround(f.s)), 0, o.scales - 1)];
    lv.tree->Knn(f.x, 1, nb);
    if (!nb.empty()) f.normal = lv.points.normals[nb[0].first].normalized();
    if (!f.normal.allFinite() || f.normal.norm() < 0.5f) f.normal = Eigen::Vector3f::UnitZ();
    const Eigen::Vector3f t1 = f.normal.unitOrthogonal(), t2 = f.normal.cross(t1).normalized();
    const float h = static_cast<float>(lv.spacing);
    double drop = 0;
    for (const Eigen::Vector3f& t : {t1, t2})
      drop += 2 * f.f - FieldAt(levels, f.x + h * t, f.s, o.scale_window, nb) - FieldAt(levels, f.x - h * t, f.s, o.scale_window, nb);
    drop /= 2 * (2 * f.f);  // f.f > 0 for a kept maximum
    if (!(drop >= o.h_min)) {
      f.keep = false;
      ++out.dropped_flat;
    }
  }
  for (std::size_t i : DropDoublets(found, levels, o.scales, out.dropped_doublets)) {
    const Found& f = found[i];
    Keypoint k;
    k.position = f.x;
    k.level = static_cast<float>(f.s);
    k.scale = static_cast<float>(o.sigma0_spacings * out.spacing * std::pow(o.scale_factor, f.s));
    k.response = static_cast<float>(f.f);
    k.normal = f.normal;
    out.keypoints.push_back(k);
  }
  progress.end();
  if (out.keypoints.empty()) {
    if (out.max_response < o.min_response)
      out.why_none = "the surface is slippable everywhere (the highest response " + std::to_string(out.max_response) +
                     " is below the minimum " + std::to_string(o.min_response) +
                     "): planes, spheres, cylinders and straight extrusions have no keypoints";
    else
      out.why_none = std::to_string(out.candidates) + " candidate maxima: " + std::to_string(out.dropped_diverging) +
                     " diverged, " + std::to_string(out.dropped_weak) + " below the minimum response after the shift, " +
                     std::to_string(out.dropped_flat) + " too flat (H_min " + std::to_string(o.h_min) + "), " +
                     std::to_string(out.dropped_doublets) + " doublets";
  }
  return out;
}

}  // namespace symscan
