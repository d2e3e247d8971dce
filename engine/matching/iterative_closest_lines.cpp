#include "engine/matching/iterative_closest_lines.h"

#include <cmath>
#include <limits>
#include <memory>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace symscan {

Status IclOptions::Validate() const {
  if (!(sigma > 0) || !std::isfinite(sigma)) return InvalidArgumentError("IclOptions.sigma must be > 0");
  if (!(max_distance_sigmas > 0)) return InvalidArgumentError("IclOptions.max_distance_sigmas must be > 0");
  if (!(max_tangent_angle_deg > 0 && max_tangent_angle_deg <= 90)) return InvalidArgumentError("IclOptions.max_tangent_angle_deg must be in (0, 90]");
  if (!(max_normal_angle_deg > 0 && max_normal_angle_deg <= 180)) return InvalidArgumentError("IclOptions.max_normal_angle_deg must be in (0, 180]");
  if (curvature_tolerance && !(*curvature_tolerance > 0)) return InvalidArgumentError("IclOptions.curvature_tolerance must be > 0");
  if (max_iterations < 1) return InvalidArgumentError("IclOptions.max_iterations must be >= 1");
  if (!(candidate_radius >= 0)) return InvalidArgumentError("IclOptions.candidate_radius must be >= 0");
  if (!(convergence > 0)) return InvalidArgumentError("IclOptions.convergence must be > 0");
  return Status::Ok();
}

StatusOr<IclResult> AlignLines(const std::vector<LineSample>& source, const std::vector<LineSample>& target,
                               const KdTree& target_tree, const RigidTransform& initial, const IclOptions& o) {
  SYMSCAN_RETURN_IF_ERROR(o.Validate());
  if (target_tree.size() != target.size()) return InvalidArgumentError("AlignLines: target tree does not index the target");
  const double cos_t = std::cos(o.max_tangent_angle_deg * M_PI / 180.0);
  const double cos_n = std::cos(o.max_normal_angle_deg * M_PI / 180.0);
  const double max_d = o.max_distance_sigmas * o.sigma;
  const double inv2s2 = 1.0 / (2.0 * o.sigma * o.sigma);
  RigidTransform T = initial;
  IclResult result;
  // The source's bounding sphere, in the current (moving) frame: the update is linearised about
  // the origin, so a sample's displacement is w x q + t.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const LineSample& s : source) centre += s.position.cast<double>();
  if (!source.empty()) centre /= static_cast<double>(source.size());
  double radius = 0;
  for (const LineSample& s : source) radius = std::max(radius, (s.position.cast<double>() - centre).norm());
  const float search_radius = o.candidate_radius > 0 ? static_cast<float>(o.candidate_radius) : std::numeric_limits<float>::infinity();
  std::vector<Neighbor> nb;
  for (int it = 0; it < o.max_iterations; ++it) {
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    double score = 0, sq = 0;
    std::size_t count = 0;
    for (const LineSample& s : source) {
      const Eigen::Vector3d q = T.Apply(s.position.cast<double>());
      // A few nearest candidates: the closest by Euclidean distance may be a different line.
      target_tree.Knn(q.cast<float>(), 4, nb, search_radius);
      const Eigen::Vector3d ty = T.ApplyToVector(s.tangent.cast<double>());
      const Eigen::Vector3d ny = T.ApplyToVector(s.normal.cast<double>());
      double best = max_d;
      const LineSample* match = nullptr;
      for (const auto& [j, d2] : nb) {
        const LineSample& x = target[j];
        if (std::fabs(ty.dot(x.tangent.cast<double>())) < cos_t) continue;
        if (ny.dot(x.normal.cast<double>()) < cos_n) continue;
        if (o.curvature_tolerance && std::fabs(s.line_curvature - x.line_curvature) > *o.curvature_tolerance) continue;
        const Eigen::Vector3d r = x.position.cast<double>() - q;
        const Eigen::Vector3d t = x.tangent.cast<double>();
        const double d = (r - t * t.dot(r)).norm();  // eq. 4.2: tangential part removed
        if (d < best) best = d, match = &x;
      }
      if (match == nullptr) continue;
      const Eigen::Vector3d t = match->tangent.cast<double>();
      const Eigen::Vector3d r = match->position.cast<double>() - q;
      const double w = std::exp(-best * best * inv2s2);
      // Model: q' = q + w x q + dt  =>  J = [ -[q]x , I ], and with P = I - t t^T the normal
      // equations gain w J^T P J and w J^T P r. In closed form (J^T v = [q x v; v]):
      // J^T P J = J^T J - u u^T with u = J^T t = [q x t; t], and
      // J^T J = [ |q|^2 I - q q^T, [q]x ; -[q]x, I ]. Lower triangle only (LDLT reads no more).
      const Eigen::Vector3d pr = r - t * t.dot(r);
      Eigen::Matrix<double, 6, 1> u;
      u << q.cross(t), t;
      Eigen::Matrix<double, 6, 6> jtj;
      const double qq = q.squaredNorm();
      jtj.topLeftCorner<3, 3>() = qq * Eigen::Matrix3d::Identity() - q * q.transpose();
      jtj.bottomLeftCorner<3, 3>() << 0, q.z(), -q.y(), -q.z(), 0, q.x(), q.y(), -q.x(), 0;
      jtj.bottomRightCorner<3, 3>().setIdentity();
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j <= i; ++j) A(i, j) += w * (jtj(i, j) - u(i) * u(j));
      b.head<3>() += w * q.cross(pr);
      b.tail<3>() += w * pr;
      score += w;
      sq += best * best;
      ++count;
    }
    result.score = score;
    result.correspondences = count;
    result.rms_distance = count ? std::sqrt(sq / count) : 0.0;
    result.iterations = it + 1;
    if (count < 3) {
      return FailedPreconditionError("AlignLines: only " + std::to_string(count) + " correspondences within " +
                                     std::to_string(max_d) + " at iteration " + std::to_string(it + 1) + " (need 3)");
    }
    // Directions no correspondence constrains (e.g. along parallel lines) get a tiny
    // regularisation instead of an arbitrary jump.
    A += 1e-9 * std::max(A.trace(), 1e-30) * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
    if (!x.allFinite()) return InternalError("AlignLines: singular system");
    const Eigen::Vector3d w = x.head<3>();
    const double angle = w.norm();
    const Eigen::Matrix3d Rd = angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    const RigidTransform delta = RigidTransform::Orthonormalized(Rd, x.tail<3>());
    const Eigen::Vector3d c = T.Apply(centre);
    T = delta * T;
    if ((w.cross(c) + x.tail<3>()).norm() + angle * radius < o.convergence * o.sigma) break;
  }
  result.transform = RigidTransform::Orthonormalized(T.linear(), T.translation());
  return result;
}

IclSolver::IclSolver(const std::vector<LineSample>& target) : target_(target) {
  positions_.reserve(target.size());
  for (const auto& s : target) positions_.push_back(s.position);
  tree_ = std::make_unique<KdTree>(positions_);
}

StatusOr<IclResult> IclSolver::Align(const std::vector<LineSample>& source, const RigidTransform& initial,
                                     const IclOptions& options) const {
  return AlignLines(source, target_, *tree_, initial, options);
}

}  // namespace symscan
