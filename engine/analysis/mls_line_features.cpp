#include "engine/analysis/mls_line_features.h"

#include <atomic>
#include <algorithm>
#include <cmath>
#include <optional>

#include <tbb/parallel_for.h>

#include "engine/analysis/slippage.h"
#include "engine/preprocess/local_quadric.h"
#include "engine/preprocess/poisson_disc_subsample.h"

namespace symscan {

Status MlsLineOptions::Validate() const {
  if (!(epsilon_feat > 0) || !std::isfinite(epsilon_feat)) return InvalidArgumentError("MlsLineOptions.epsilon_feat must be > 0");
  if (!(window_radius_sigmas >= 1 && window_radius_sigmas <= 4)) return InvalidArgumentError("MlsLineOptions.window_radius_sigmas must be in [1, 4]");
  if (!(max_slippage_ratio > 0 && max_slippage_ratio <= 1)) return InvalidArgumentError("MlsLineOptions.max_slippage_ratio must be in (0, 1]");
  if (!(min_constraint_ratio >= 0 && min_constraint_ratio < 1)) return InvalidArgumentError("MlsLineOptions.min_constraint_ratio must be in [0, 1)");
  if (!(max_move > 0)) return InvalidArgumentError("MlsLineOptions.max_move must be > 0");
  if (max_iterations < 1) return InvalidArgumentError("MlsLineOptions.max_iterations must be >= 1");
  if (line_search_steps < 2) return InvalidArgumentError("MlsLineOptions.line_search_steps must be >= 2");
  if (!(min_curvature >= 0)) return InvalidArgumentError("MlsLineOptions.min_curvature must be >= 0");
  if (!(straight_curvature >= 0)) return InvalidArgumentError("MlsLineOptions.straight_curvature must be >= 0");
  if (!(max_line_curvature > 0)) return InvalidArgumentError("MlsLineOptions.max_line_curvature must be > 0");
  if (!(seed_radius > 0 && seed_radius <= 2)) return InvalidArgumentError("MlsLineOptions.seed_radius must be in (0, 2]");
  if (!(merge_radius >= 0 && merge_radius <= 1)) return InvalidArgumentError("MlsLineOptions.merge_radius must be in [0, 1]");
  if (!(normal_flip_cos >= -1 && normal_flip_cos <= 0)) return InvalidArgumentError("MlsLineOptions.normal_flip_cos must be in [-1, 0]");
  if (!(corner_window_scale >= 0.25 && corner_window_scale <= 1)) return InvalidArgumentError("MlsLineOptions.corner_window_scale must be in [0.25, 1]");
  if (trace_rounds < 0 || trace_rounds > 100) return InvalidArgumentError("MlsLineOptions.trace_rounds must be in [0, 100]");
  if (!(trace_step > 0 && trace_step <= 2)) return InvalidArgumentError("MlsLineOptions.trace_step must be in (0, 2]");
  return Status::Ok();
}

namespace {

enum class Outcome { kAccepted, kFewNeighbors, kSlippage, kMoved, kFlat, kTightArc };

class Projector {
 public:
  // `scale` shrinks the window (sigma = scale x eps_feat) and the neighbour minimum with its
  // area; the seed's search range (max_move x eps_feat) stays.
  Projector(const PointCloud& cloud, const KdTree& tree, const MlsLineOptions& o, double scale = 1.0)
      : cloud_(cloud), tree_(tree), o_(o), sigma_(o.epsilon_feat * scale),
        radius_(static_cast<float>(o.epsilon_feat * scale * o.window_radius_sigmas)),
        reach_(o.epsilon_feat * o.max_move),
        min_neighbors_(std::max<std::size_t>(12, static_cast<std::size_t>(static_cast<double>(o.min_neighbors) * scale * scale))) {}

  // True after a kSlippage outcome at the seed's first window when that window held no slippable
  // motion at all (a corner: lambda_2 well above zero and lambda_1 close to it).
  bool rigid_at_seed() const { return rigid_at_seed_; }
  // Mean curvature of this projector's quadric fit at p (normal n).
  double SurfaceCurvature(const Eigen::Vector3d& p, const Eigen::Vector3d& n) { return CurvatureAt(p, n); }

  Outcome Project(const Eigen::Vector3d& seed, LineSample& out) {
    Eigen::Vector3d p = seed;
    Eigen::Vector3d n;
    SlippageAnalysis sa;
    rigid_at_seed_ = false;
    for (int it = 0; it < o_.max_iterations; ++it) {
      tree_.Radius(p.cast<float>(), radius_, nb_);
      if (nb_.size() < min_neighbors_) return Outcome::kFewNeighbors;
      sa = AnalyzeSlippageNeighbors(cloud_.positions, cloud_.normals, nb_, p, sigma_);
      if (!IsOneDimensional(sa)) {
        rigid_at_seed_ = it == 0 && sa.eigenvalues(5) > 0 && sa.eigenvalues(1) >= o_.min_constraint_ratio * sa.eigenvalues(5);
        return Outcome::kSlippage;
      }
      n = WeightedNormal(p);
      const SlippableMotion m = sa.Motion(0);
      Eigen::Vector3d s = m.VelocityAt(p);
      Eigen::Vector3d d = s.cross(n);
      if (d.norm() < 1e-12) return Outcome::kSlippage;
      d.normalize();
      // Bracketed search for max |H| along d within +-eps_feat of the current point.
      const double step = reach_ / o_.line_search_steps;
      double best_t = 0, best_h = -1;
      std::vector<double> hs(2 * o_.line_search_steps + 1, 0.0);
      for (int k = -o_.line_search_steps; k <= o_.line_search_steps; ++k) {
        const double h = std::fabs(CurvatureAt(p + k * step * d, n));
        hs[k + o_.line_search_steps] = h;
        if (h > best_h) best_h = h, best_t = k * step;
      }
      // Parabolic refinement around the discrete maximum.
      const int kb = static_cast<int>(std::lround(best_t / step)) + o_.line_search_steps;
      if (kb > 0 && kb < static_cast<int>(hs.size()) - 1) {
        const double a = hs[kb - 1], b = hs[kb], c = hs[kb + 1];
        const double den = a - 2 * b + c;
        if (den < 0) best_t += 0.5 * step * (a - c) / den;
      }
      const Eigen::Vector3d next = p + best_t * d;
      const double moved = (next - p).norm();
      p = next;
      if ((p - seed).norm() > reach_) return Outcome::kMoved;
      if (moved < 0.05 * step) break;
    }
    // Final point: curvature, surface height, slippage (thesis: "recompute the slippage
    // analysis at the final feature point and store the first eigenvector").
    tree_.Radius(p.cast<float>(), radius_, nb_);
    if (nb_.size() < min_neighbors_) return Outcome::kFewNeighbors;
    n = WeightedNormal(p);
    const LocalQuadric q = FitLocalQuadric(cloud_.positions, nb_, p, n, sigma_);
    if (!q.ok || std::fabs(q.mean_curvature) < o_.min_curvature / sigma_) return Outcome::kFlat;
    if (std::fabs(q.height) < sigma_) p += q.height * n;
    sa = AnalyzeSlippageNeighbors(cloud_.positions, cloud_.normals, nb_, p, sigma_);
    if (!IsOneDimensional(sa)) return Outcome::kSlippage;
    if ((p - seed).norm() > reach_) return Outcome::kMoved;
    const SlippableMotion m = sa.Motion(0);
    Eigen::Vector3d t = m.VelocityAt(p);
    t -= n * n.dot(t);
    if (t.norm() < 1e-12) return Outcome::kSlippage;
    t.normalize();
    out.position = p.cast<float>();
    out.tangent = t.cast<float>();
    out.normal = n.cast<float>();
    out.surface_curvature = static_cast<float>(q.mean_curvature);
    double kappa = m.CurvatureAt(p);
    if (kappa > o_.max_line_curvature / sigma_) return Outcome::kTightArc;
    if (kappa < o_.straight_curvature / sigma_) kappa = 0;
    out.line_curvature = static_cast<float>(kappa);
    if (kappa > 0) {
      const double w2 = m.rotation.squaredNorm();
      const Eigen::Vector3d v = m.VelocityAt(p);
      out.axis = m.rotation.normalized().cast<float>();
      // Closest point of the screw axis to p: p + (w x v) / |w|^2.
      out.axis_point = (p + m.rotation.cross(v) / w2).cast<float>();
    }
    out.strength = static_cast<float>(1.0 - sa.eigenvalues(0) / std::max(sa.eigenvalues(1), 1e-300));
    return Outcome::kAccepted;
  }

 private:
  bool IsOneDimensional(const SlippageAnalysis& sa) const {
    const double l1 = sa.eigenvalues(0), l2 = sa.eigenvalues(1), l6 = sa.eigenvalues(5);
    if (!(l6 > 0)) return false;
    if (l1 > o_.max_slippage_ratio * l2) return false;
    return l2 >= o_.min_constraint_ratio * l6;
  }
  Eigen::Vector3d WeightedNormal(const Eigen::Vector3d& p) const {
    const double inv2s2 = 1.0 / (2.0 * sigma_ * sigma_);
    // Normals may disagree in sign across an edge; align them to the nearest point's normal.
    std::uint32_t nearest = nb_.front().first;
    float best = 1e30f;
    for (const auto& [j, d] : nb_) {
      const float dd = (cloud_.positions[j].cast<double>() - p).squaredNorm();
      if (dd < best) best = dd, nearest = j;
    }
    const Eigen::Vector3f ref = cloud_.normals[nearest];
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    for (const auto& [j, d] : nb_) {
      const Eigen::Vector3f& nj = cloud_.normals[j];
      const double w = std::exp(-(cloud_.positions[j].cast<double>() - p).squaredNorm() * inv2s2);
      acc += (nj.dot(ref) < o_.normal_flip_cos ? -w : w) * nj.cast<double>();
    }
    return acc.norm() > 0 ? Eigen::Vector3d(acc.normalized()) : ref.cast<double>();
  }
  double CurvatureAt(const Eigen::Vector3d& q, const Eigen::Vector3d& n) {
    tree_.Radius(q.cast<float>(), radius_, nb2_);
    if (nb2_.size() < 6) return 0.0;
    const LocalQuadric fit = FitLocalQuadric(cloud_.positions, nb2_, q, n, sigma_);
    return fit.ok ? fit.mean_curvature : 0.0;
  }

  const PointCloud& cloud_;
  const KdTree& tree_;
  const MlsLineOptions& o_;
  double sigma_;
  float radius_;
  double reach_;
  std::size_t min_neighbors_;
  bool rigid_at_seed_ = false;
  std::vector<Neighbor> nb_, nb2_;
};


// Beyond the thesis (MlsLineOptions::trace_rounds): seeds fall at random within eps_feat of a
// line, and near a corner even the small window reaches the corner from a seed beside the line.
// Seeds placed on the line's own continuation, trace_step x eps_feat beyond each sample where no
// sample is yet, are projected with the small window; a projection that lands on the line
// (within 0.3 eps_feat of it, tangent within 20 deg) extends it, and the new samples seed the
// next round. Lines then run into their corners and across gaps the seeds left.
Status TraceLineEnds(const PointCloud& cloud, const KdTree& tree, const MlsLineOptions& options,
                     std::vector<LineSample>& raw, MlsLineResult& result, Progress& progress) {
  if (options.trace_rounds <= 0 || raw.empty()) return Status::Ok();
  const double step = options.trace_step * options.epsilon_feat;
  const double occupied = 0.6 * options.epsilon_feat;
  const double on_line = 0.3 * options.epsilon_feat;
  const double cos_tangent = std::cos(20.0 * 3.14159265358979 / 180.0);
  std::vector<LineSample> frontier = raw;
  for (int round = 0; round < options.trace_rounds && !frontier.empty(); ++round) {
    std::vector<Eigen::Vector3f> positions(raw.size());
    for (std::size_t i = 0; i < raw.size(); ++i) positions[i] = raw[i].position;
    const KdTree existing(positions);
    struct Candidate {
      Eigen::Vector3d seed;
      std::size_t from;
    };
    std::vector<Candidate> candidates;
    std::vector<Neighbor> nb;
    for (std::size_t f = 0; f < frontier.size(); ++f) {
      for (const double sign : {-1.0, 1.0}) {
        const Eigen::Vector3d q = frontier[f].position.cast<double>() + sign * step * frontier[f].tangent.cast<double>();
        existing.Knn(q.cast<float>(), 1, nb, static_cast<float>(occupied));
        if (nb.empty()) candidates.push_back({q, f});
      }
    }
    std::vector<std::optional<LineSample>> traced(candidates.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, candidates.size(), 32), [&](const tbb::blocked_range<std::size_t>& r) {
      Projector coarse(cloud, tree, options);
      Projector fine(cloud, tree, options, options.corner_window_scale);
      for (std::size_t c = r.begin(); c != r.end(); ++c) {
        LineSample ls;
        if (fine.Project(candidates[c].seed, ls) != Outcome::kAccepted) continue;
        const LineSample& from = frontier[candidates[c].from];
        const Eigen::Vector3d d = (ls.position - from.position).cast<double>();
        const Eigen::Vector3d t = from.tangent.cast<double>();
        if ((d - d.dot(t) * t).norm() > on_line || std::abs(ls.tangent.dot(from.tangent)) < cos_tangent) continue;
        ls.surface_curvature = static_cast<float>(coarse.SurfaceCurvature(ls.position.cast<double>(), ls.normal.cast<double>()));
        traced[c] = ls;
      }
    });
    if (progress.was_interrupted()) return CancelledError("ExtractMlsLineFeatures: cancelled");
    // In candidate order; a candidate landing where an earlier one of this round did is dropped.
    frontier.clear();
    for (const auto& t : traced) {
      if (!t) continue;
      bool near = false;
      for (const LineSample& f : frontier) near = near || (f.position - t->position).norm() < occupied;
      if (near) continue;
      frontier.push_back(*t);
      raw.push_back(*t);
      ++result.traced;
    }
  }
  return Status::Ok();
}

}  // namespace

StatusOr<MlsLineResult> ExtractMlsLineFeatures(const PointCloud& cloud, const KdTree& tree,
                                               const MlsLineOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!cloud.has_normals()) return FailedPreconditionError("ExtractMlsLineFeatures: the cloud has no normals");
  SYMSCAN_ASSIGN_OR_RETURN(auto seeds, PoissonDiscSubsample(cloud.positions, {.radius = options.seed_radius * options.epsilon_feat, .seed = options.seed}));
  MlsLineResult result;
  result.seeds = seeds.size();
  std::vector<std::optional<LineSample>> projected(seeds.size());
  std::vector<Outcome> outcome(seeds.size(), Outcome::kFlat);
  std::atomic<std::size_t> done{0};
  std::atomic<bool> stopped{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, seeds.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    if (stopped) return;
    Projector proj(cloud, tree, options);
    Projector fine(cloud, tree, options, options.corner_window_scale);
    for (std::size_t s = r.begin(); s != r.end(); ++s) {
      LineSample ls;
      const Eigen::Vector3d seed = cloud.positions[seeds[s]].cast<double>();
      outcome[s] = proj.Project(seed, ls);
      // Near a corner the window holds the other edges too and nothing slips; a smaller window
      // sees the one edge, so lines reach towards the corner (bases form there).
      if (outcome[s] == Outcome::kSlippage && proj.rigid_at_seed() && options.corner_window_scale < 1) {
        outcome[s] = fine.Project(seed, ls);
        if (outcome[s] == Outcome::kAccepted) {
          ls.surface_curvature = static_cast<float>(proj.SurfaceCurvature(ls.position.cast<double>(), ls.normal.cast<double>()));
        }
      }
      if (outcome[s] == Outcome::kAccepted) projected[s] = ls;
    }
    const std::size_t d = done.fetch_add(r.size()) + r.size();
    if (progress.was_interrupted(static_cast<int>(100 * d / std::max<std::size_t>(1, seeds.size())))) stopped = true;
  });
  if (stopped) return CancelledError("ExtractMlsLineFeatures: cancelled");
  std::vector<LineSample> raw;
  for (std::size_t s = 0; s < seeds.size(); ++s) {
    switch (outcome[s]) {
      case Outcome::kAccepted: raw.push_back(*projected[s]); break;
      case Outcome::kFewNeighbors: ++result.rejected_few_neighbors; break;
      case Outcome::kSlippage: ++result.rejected_slippage; break;
      case Outcome::kMoved: ++result.rejected_moved; break;
      case Outcome::kFlat: ++result.rejected_flat; break;
      case Outcome::kTightArc: ++result.rejected_tight_arc; break;
    }
  }
  SYMSCAN_RETURN_IF_ERROR(TraceLineEnds(cloud, tree, options, raw, result, progress));
  if (options.merge_radius > 0 && raw.size() > 1) {
    std::vector<Eigen::Vector3f> pos(raw.size());
    for (std::size_t i = 0; i < raw.size(); ++i) pos[i] = raw[i].position;
    SYMSCAN_ASSIGN_OR_RETURN(auto keep, PoissonDiscSubsample(pos, {.radius = options.merge_radius * options.epsilon_feat, .seed = options.seed + 7}));
    result.merged = raw.size() - keep.size();
    result.samples.reserve(keep.size());
    for (auto i : keep) result.samples.push_back(raw[i]);
  } else {
    result.samples = std::move(raw);
  }
  return result;
}

}  // namespace symscan
