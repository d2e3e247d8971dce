#include "engine/preprocess/local_quadric.h"

#include <cmath>

#include <Eigen/Cholesky>

namespace symscan {

LocalQuadric FitLocalQuadric(const std::vector<Eigen::Vector3f>& points, const std::vector<Neighbor>& neighbors,
                             const Eigen::Vector3d& center, const Eigen::Vector3d& normal, double sigma) {
  LocalQuadric out;
  if (neighbors.size() < 6) return out;
  const Eigen::Vector3d n = normal.normalized();
  Eigen::Vector3d u = n.unitOrthogonal();
  Eigen::Vector3d v = n.cross(u);
  const double inv2s2 = 1.0 / (2.0 * sigma * sigma);
  // Coordinates are scaled by 1/sigma so the normal equations stay well conditioned.
  const double inv_s = 1.0 / sigma;
  Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> atb = Eigen::Matrix<double, 6, 1>::Zero();
  for (const auto& nb : neighbors) {
    const Eigen::Vector3d q = points[nb.first].cast<double>() - center;
    const double w = std::exp(-q.squaredNorm() * inv2s2);
    const double x = q.dot(u) * inv_s, y = q.dot(v) * inv_s, h = q.dot(n) * inv_s;
    Eigen::Matrix<double, 6, 1> row;
    row << x * x, x * y, y * y, x, y, 1.0;
    // Lower triangle only (LDLT reads no more): half the work of the full outer product, and
    // the same sums as (w * row) * row^T there.
    for (int a = 0; a < 6; ++a) {
      const double wa = w * row(a);
      for (int b = 0; b <= a; ++b) ata(a, b) += wa * row(b);
    }
    atb.noalias() += w * h * row;
    out.total_weight += w;
  }
  Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(ata);
  if (ldlt.info() != Eigen::Success || !(std::fabs(ldlt.vectorD().minCoeff()) > 1e-12 * std::fabs(ldlt.vectorD().maxCoeff()))) {
    return out;
  }
  const Eigen::Matrix<double, 6, 1> c = ldlt.solve(atb);
  if (!c.allFinite()) return out;
  // Undo the 1/sigma scaling: h = s*H(x/s, y/s) -> second derivatives scale with 1/s.
  const double a = c(0) * inv_s, b = c(1) * inv_s, cc = c(2) * inv_s, d = c(3), e = c(4);
  const double fu = d, fv = e, fuu = 2 * a, fuv = b, fvv = 2 * cc;
  const double g = 1 + fu * fu + fv * fv;
  out.mean_curvature = ((1 + fv * fv) * fuu - 2 * fu * fv * fuv + (1 + fu * fu) * fvv) / (2 * std::pow(g, 1.5));
  out.gauss_curvature = (fuu * fvv - fuv * fuv) / (g * g);
  out.height = c(5) * sigma;
  out.surface_normal = (n - fu * u - fv * v).normalized();
  out.ok = true;
  return out;
}

}  // namespace symscan
