#include "engine/analysis/border_line_features.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>
#include <optional>

#include <Eigen/Eigenvalues>
#include <tbb/parallel_for.h>

#include "engine/preprocess/local_quadric.h"
#include "engine/preprocess/poisson_disc_subsample.h"

namespace symscan {

Status BorderLineOptions::Validate() const {
  if (!(epsilon_res > 0) || !std::isfinite(epsilon_res)) return InvalidArgumentError("BorderLineOptions.epsilon_res must be > 0");
  if (!(epsilon_feat > 0) || !std::isfinite(epsilon_feat)) return InvalidArgumentError("BorderLineOptions.epsilon_feat must be > 0");
  if (!(neighborhood_res >= 1 && neighborhood_res <= 10)) return InvalidArgumentError("BorderLineOptions.neighborhood_res must be in [1, 10]");
  if (min_neighbors < 3) return InvalidArgumentError("BorderLineOptions.min_neighbors must be >= 3");
  if (!(min_gap_deg >= 60 && min_gap_deg <= 300)) return InvalidArgumentError("BorderLineOptions.min_gap_deg must be in [60, 300]");
  if (!(sample_spacing > 0 && sample_spacing <= 2)) return InvalidArgumentError("BorderLineOptions.sample_spacing must be in (0, 2]");
  if (!(fit_radius >= 0.25 && fit_radius <= 4)) return InvalidArgumentError("BorderLineOptions.fit_radius must be in [0.25, 4]");
  if (min_fit_points < 3) return InvalidArgumentError("BorderLineOptions.min_fit_points must be >= 3");
  if (!(max_fit_residual > 0)) return InvalidArgumentError("BorderLineOptions.max_fit_residual must be > 0");
  if (!(max_line_curvature > 0)) return InvalidArgumentError("BorderLineOptions.max_line_curvature must be > 0");
  if (!(straight_curvature >= 0)) return InvalidArgumentError("BorderLineOptions.straight_curvature must be >= 0");
  if (!(exclusion >= 0)) return InvalidArgumentError("BorderLineOptions.exclusion must be >= 0");
  if (!(sheet_offset_res > 0)) return InvalidArgumentError("BorderLineOptions.sheet_offset_res must be > 0");
  if (!(sheet_offset_noise >= 0)) return InvalidArgumentError("BorderLineOptions.sheet_offset_noise must be >= 0");
  if (!(noise >= 0) || !std::isfinite(noise)) return InvalidArgumentError("BorderLineOptions.noise must be >= 0");
  if (!(sheet_angle_deg > 0 && sheet_angle_deg <= 180)) return InvalidArgumentError("BorderLineOptions.sheet_angle_deg must be in (0, 180]");
  if (!(beyond_radius > 0 && beyond_radius <= 4)) return InvalidArgumentError("BorderLineOptions.beyond_radius must be in (0, 4]");
  if (!(beyond_offset_res >= 0)) return InvalidArgumentError("BorderLineOptions.beyond_offset_res must be >= 0");
  if (!(curvature_window > 0 && curvature_window <= 4)) return InvalidArgumentError("BorderLineOptions.curvature_window must be in (0, 4]");
  return Status::Ok();
}

namespace {

// Two unit vectors spanning the plane orthogonal to n.
void TangentBasis(const Eigen::Vector3d& n, Eigen::Vector3d& u, Eigen::Vector3d& v) {
  const Eigen::Vector3d a = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  u = n.cross(a).normalized();
  v = n.cross(u);
}

// Largest angle between consecutive neighbours around p in its tangent plane (radians); `gap`
// is set to the unit direction that bisects it.
double LargestGap(const PointCloud& cloud, std::uint32_t i, const std::vector<Neighbor>& nb, double sheet,
                  double sheet_cos, std::vector<double>& angles, Eigen::Vector3d& gap_dir) {
  const Eigen::Vector3d p = cloud.positions[i].cast<double>();
  const Eigen::Vector3d n = cloud.normals[i].cast<double>();
  Eigen::Vector3d u, v;
  TangentBasis(n, u, v);
  angles.clear();
  for (const auto& [j, d2] : nb) {
    if (j == i) continue;
    const Eigen::Vector3d d = cloud.positions[j].cast<double>() - p;
    const double x = d.dot(u), y = d.dot(v);
    // A neighbour on another sheet (a side face below the border) would project into the gap.
    if (x * x + y * y < 1e-24 || std::abs(d.dot(n)) > sheet || cloud.normals[j].cast<double>().dot(n) < sheet_cos) continue;
    angles.push_back(std::atan2(y, x));
  }
  if (angles.size() < 2) return 0;  // isolated: no border to speak of
  std::sort(angles.begin(), angles.end());
  double gap = angles.front() + 2 * std::numbers::pi - angles.back();
  double mid = angles.back() + 0.5 * gap;
  for (std::size_t k = 1; k < angles.size(); ++k) {
    if (angles[k] - angles[k - 1] > gap) gap = angles[k] - angles[k - 1], mid = angles[k - 1] + 0.5 * gap;
  }
  gap_dir = std::cos(mid) * u + std::sin(mid) * v;
  return gap;
}

// True when the surface ends at p because it turns away: beyond the border (on the gap's side,
// or under it) there are points below the tangent plane, the barely sampled side of a board or
// of a letter standing proud, or the surface behind an occluding edge. A border made by the
// scanner's view alone (an occlusion shadow, whose occluder lies above the surface, or the
// scan's extent, with nothing beyond) has none.
bool TurnsAway(const PointCloud& cloud, const KdTree& tree, std::uint32_t i, const Eigen::Vector3d& gap_dir,
               const BorderLineOptions& o, std::vector<Neighbor>& nb) {
  const Eigen::Vector3d p = cloud.positions[i].cast<double>();
  const Eigen::Vector3d n = cloud.normals[i].cast<double>();
  tree.Radius(cloud.positions[i], static_cast<float>(o.beyond_radius * o.epsilon_feat), nb);
  const double below = o.beyond_offset_res * o.epsilon_res;
  const double behind = -o.epsilon_res;
  std::size_t count = 0;
  for (const auto& [j, d2] : nb) {
    const Eigen::Vector3d d = cloud.positions[j].cast<double>() - p;
    if (d.dot(n) < -below && d.dot(gap_dir) > behind && ++count >= o.min_beyond_points) return true;
  }
  return false;
}

enum class Outcome { kAccepted, kFewPoints, kResidual, kTightArc };

// Fits the border through the border points of c's own sheet near it (normals within
// sheet_angle_deg: at a crease both faces end, one border row each): their principal axes give a
// frame (x along the border), and y(x), z(x) are fitted as quadratics, which gives the position
// (x = 0), the tangent and the curvature vector of the border as a space curve.
Outcome FitBorder(const std::vector<Eigen::Vector3f>& border, const std::vector<Eigen::Vector3f>& border_normals,
                  const KdTree& border_tree, std::uint32_t c, const BorderLineOptions& o, double sheet_cos,
                  std::vector<Neighbor>& nb, LineSample& out) {
  const Eigen::Vector3d p = border[c].cast<double>();
  const Eigen::Vector3d n = border_normals[c].cast<double>();
  border_tree.Radius(border[c], static_cast<float>(o.fit_radius * o.epsilon_feat), nb);
  std::erase_if(nb, [&](const Neighbor& q) { return border_normals[q.first].cast<double>().dot(n) < sheet_cos; });
  if (nb.size() < o.min_fit_points) return Outcome::kFewPoints;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& [j, d2] : nb) mean += border[j].cast<double>();
  mean /= static_cast<double>(nb.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& [j, d2] : nb) {
    const Eigen::Vector3d d = border[j].cast<double>() - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d e1 = eig.eigenvectors().col(2), e2 = eig.eigenvectors().col(1), e3 = eig.eigenvectors().col(0);
  // Least squares y = a + b x + c x^2 and z = a' + b' x + c' x^2, relative to p.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d ry = Eigen::Vector3d::Zero(), rz = Eigen::Vector3d::Zero();
  for (const auto& [j, d2] : nb) {
    const Eigen::Vector3d d = border[j].cast<double>() - p;
    const Eigen::Vector3d f(1, d.dot(e1), d.dot(e1) * d.dot(e1));
    A += f * f.transpose();
    ry += f * d.dot(e2);
    rz += f * d.dot(e3);
  }
  const auto ldlt = A.ldlt();
  const Eigen::Vector3d cy = ldlt.solve(ry), cz = ldlt.solve(rz);
  if (!cy.allFinite() || !cz.allFinite()) return Outcome::kResidual;
  double ss = 0;
  for (const auto& [j, d2] : nb) {
    const Eigen::Vector3d d = border[j].cast<double>() - p;
    const double x = d.dot(e1);
    const double ey = d.dot(e2) - (cy(0) + cy(1) * x + cy(2) * x * x);
    const double ez = d.dot(e3) - (cz(0) + cz(1) * x + cz(2) * x * x);
    ss += ey * ey + ez * ez;
  }
  if (std::sqrt(ss / static_cast<double>(nb.size())) > o.max_fit_residual * o.epsilon_res) return Outcome::kResidual;
  const Eigen::Vector3d velocity = e1 + cy(1) * e2 + cz(1) * e3;
  const double speed2 = velocity.squaredNorm();
  const Eigen::Vector3d tangent = velocity / std::sqrt(speed2);
  // Curvature vector of the space curve: the acceleration's part across the tangent / speed^2.
  Eigen::Vector3d accel = 2 * cy(2) * e2 + 2 * cz(2) * e3;
  accel -= tangent * tangent.dot(accel);
  const Eigen::Vector3d k = accel / speed2;
  double kappa = k.norm();
  if (kappa > o.max_line_curvature / o.epsilon_feat) return Outcome::kTightArc;
  const Eigen::Vector3d pos = p + cy(0) * e2 + cz(0) * e3;
  Eigen::Vector3d normal = n - tangent * tangent.dot(n);
  if (normal.norm() < 1e-6) return Outcome::kResidual;
  out.position = pos.cast<float>();
  out.tangent = tangent.cast<float>();
  out.normal = normal.normalized().cast<float>();
  out.strength = 1.0f;
  if (kappa < o.straight_curvature / o.epsilon_feat) kappa = 0;
  out.line_curvature = static_cast<float>(kappa);
  out.axis = Eigen::Vector3f::Zero();
  out.axis_point = Eigen::Vector3f::Zero();
  if (kappa > 0) {
    // An arc: the rotation axis is normal to its osculating plane, through its centre.
    out.axis = tangent.cross(k).normalized().cast<float>();
    out.axis_point = (pos + k / (kappa * kappa)).cast<float>();
  }
  return Outcome::kAccepted;
}

}  // namespace

StatusOr<BorderLineResult> ExtractBorderLineFeatures(const PointCloud& cloud, const KdTree& tree,
                                                     const std::vector<LineSample>& existing,
                                                     const BorderLineOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!cloud.has_normals()) return FailedPreconditionError("ExtractBorderLineFeatures: the cloud has no normals");
  BorderLineResult result;
  const std::size_t n = cloud.positions.size();
  std::vector<std::uint8_t> is_border(n, 0);  // 1 = border, 2 = a border of the view only
  const float radius = static_cast<float>(options.neighborhood_res * options.epsilon_res);
  const double min_gap = options.min_gap_deg * std::numbers::pi / 180.0;
  const double sheet = std::max(options.sheet_offset_res * options.epsilon_res, options.sheet_offset_noise * options.noise);
  const double sheet_cos = std::cos(options.sheet_angle_deg * std::numbers::pi / 180.0);
  std::atomic<std::size_t> done{0};
  std::atomic<bool> stopped{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    if (stopped) return;
    std::vector<Neighbor> nb;
    std::vector<double> angles;
    Eigen::Vector3d gap_dir;
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const auto id = static_cast<std::uint32_t>(i);
      tree.Radius(cloud.positions[i], radius, nb);
      if (nb.size() < options.min_neighbors) continue;
      if (LargestGap(cloud, id, nb, sheet, sheet_cos, angles, gap_dir) < min_gap) continue;
      if (options.min_beyond_points > 0 && !TurnsAway(cloud, tree, id, gap_dir, options, nb)) {
        is_border[i] = 2;
        continue;
      }
      is_border[i] = 1;
    }
    const std::size_t d = done.fetch_add(r.size()) + r.size();
    if (progress.was_interrupted(static_cast<int>(50 * d / std::max<std::size_t>(1, n)))) stopped = true;
  });
  if (stopped) return CancelledError("ExtractBorderLineFeatures: cancelled");
  std::vector<Eigen::Vector3f> border;
  std::vector<Eigen::Vector3f> border_normals;
  for (std::size_t i = 0; i < n; ++i) {
    result.view_border_points += is_border[i] == 2;
    if (is_border[i] != 1) continue;
    border.push_back(cloud.positions[i]);
    border_normals.push_back(cloud.normals[i]);
  }
  result.border_points = border.size();
  if (border.size() < options.min_fit_points) return result;
  SYMSCAN_ASSIGN_OR_RETURN(const auto picks,
                           PoissonDiscSubsample(border, {.radius = options.sample_spacing * options.epsilon_feat, .seed = options.seed}));
  result.candidates = picks.size();
  const KdTree border_tree(border);
  std::vector<Eigen::Vector3f> existing_positions(existing.size());
  for (std::size_t i = 0; i < existing.size(); ++i) existing_positions[i] = existing[i].position;
  const KdTree existing_tree(existing_positions);
  const float exclusion = static_cast<float>(options.exclusion * options.epsilon_feat);
  const double sigma = options.curvature_window * options.epsilon_feat;
  std::vector<std::optional<LineSample>> fitted(picks.size());
  std::vector<Outcome> outcome(picks.size(), Outcome::kFewPoints);
  std::vector<std::uint8_t> near_line(picks.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, picks.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Neighbor> nb, nb2;
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      const std::uint32_t c = picks[k];
      LineSample ls;
      ls.normal = border_normals[c];
      outcome[k] = FitBorder(border, border_normals, border_tree, c, options, sheet_cos, nb, ls);
      if (outcome[k] != Outcome::kAccepted) continue;
      if (!existing.empty() && exclusion > 0) {
        existing_tree.Knn(ls.position, 1, nb2, exclusion);
        if (!nb2.empty()) {
          near_line[k] = 1;
          continue;
        }
      }
      tree.Radius(ls.position, static_cast<float>(2 * sigma), nb2);
      const LocalQuadric q = FitLocalQuadric(cloud.positions, nb2, ls.position.cast<double>(), ls.normal.cast<double>(), sigma);
      ls.surface_curvature = q.ok ? static_cast<float>(q.mean_curvature) : 0.0f;
      fitted[k] = ls;
    }
  });
  if (progress.was_interrupted(100)) return CancelledError("ExtractBorderLineFeatures: cancelled");
  for (std::size_t k = 0; k < picks.size(); ++k) {
    if (near_line[k]) {
      ++result.rejected_near_line;
      continue;
    }
    switch (outcome[k]) {
      case Outcome::kAccepted: result.samples.push_back(*fitted[k]); break;
      case Outcome::kFewPoints: ++result.rejected_few_points; break;
      case Outcome::kResidual: ++result.rejected_residual; break;
      case Outcome::kTightArc: ++result.rejected_tight_arc; break;
    }
  }
  result.kept = result.samples.size();
  return result;
}

}  // namespace symscan
