#include "engine/analysis/slippage.h"

#include <cmath>

#include <Eigen/Eigenvalues>

namespace symscan {
namespace {

// Accumulates eq. 2.1 in a local frame; `Finish` normalises and decomposes.
class HessianBuilder {
 public:
  HessianBuilder(const Eigen::Vector3d& box_center, double scale) : c_(box_center), inv_scale_(1.0 / scale) {}
  void Add(const Eigen::Vector3d& p, const Eigen::Vector3d& n, double w) {
    const Eigen::Vector3d x = (p - c_) * inv_scale_;
    Eigen::Matrix<double, 6, 1> row;
    row.head<3>() = x.cross(n);
    row.tail<3>() = n;
    // Lower triangle only (the eigen solver reads no more): half the work, the same sums.
    for (int a = 0; a < 6; ++a) {
      const double wa = w * row(a);
      for (int b = 0; b <= a; ++b) m_(a, b) += wa * row(b);
    }
    weight_ += w;
    ++count_;
  }
  SlippageAnalysis Finish(double scale) const {
    SlippageAnalysis a;
    a.center = c_;
    a.scale = scale;
    a.total_weight = weight_;
    a.point_count = count_;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(m_);
    a.eigenvalues = es.eigenvalues().cwiseMax(0.0);
    a.eigenvectors = es.eigenvectors();
    return a;
  }

 private:
  Eigen::Vector3d c_;
  double inv_scale_;
  Eigen::Matrix<double, 6, 6> m_ = Eigen::Matrix<double, 6, 6>::Zero();
  double weight_ = 0;
  std::size_t count_ = 0;
};

}  // namespace

double SlippableMotion::CurvatureAt(const Eigen::Vector3d& x) const {
  const double speed = VelocityAt(x).norm();
  const double omega = rotation.norm();
  if (omega == 0.0) return 0.0;
  if (speed < 1e-300) return 1e300;
  return omega / speed;
}

SlippableMotion SlippageAnalysis::Motion(int i) const {
  // Local: x_l' = w x x_l + t_l with x_l = (x - c)/L  =>  x' = w x (x - c) + L t_l.
  SlippableMotion m;
  m.rotation = eigenvectors.col(i).head<3>();
  m.translation = scale * eigenvectors.col(i).tail<3>();
  m.center = center;
  return m;
}

double SlippageAnalysis::RelativeEigenvalue(int i) const {
  return eigenvalues(5) > 0 ? eigenvalues(i) / eigenvalues(5) : 0.0;
}

int SlippageAnalysis::SlippableCount(double threshold) const {
  int c = 0;
  for (int i = 0; i < 6; ++i) c += RelativeEigenvalue(i) < threshold ? 1 : 0;
  return c;
}

SlippageAnalysis AnalyzeSlippage(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                                 const std::vector<double>& weights) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& p : points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const double scale = std::max((hi - lo).maxCoeff(), 1e-30);
  HessianBuilder b(0.5 * (lo + hi), scale);
  for (std::size_t i = 0; i < points.size(); ++i) b.Add(points[i], normals[i].normalized(), weights.empty() ? 1.0 : weights[i]);
  return b.Finish(scale);
}

Status SlippageOptions::Validate() const {
  if (!(sigma > 0) || !std::isfinite(sigma)) return InvalidArgumentError("SlippageOptions.sigma must be > 0");
  if (!(radius_sigmas >= 1 && radius_sigmas <= 5)) return InvalidArgumentError("SlippageOptions.radius_sigmas must be in [1, 5]");
  return Status::Ok();
}

SlippageAnalysis AnalyzeSlippageNeighbors(const std::vector<Eigen::Vector3f>& positions,
                                          const std::vector<Eigen::Vector3f>& normals,
                                          const std::vector<Neighbor>& neighbors, const Eigen::Vector3d& center,
                                          double sigma) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
  for (const auto& nb : neighbors) lo = lo.cwiseMin(positions[nb.first]), hi = hi.cwiseMax(positions[nb.first]);
  if (neighbors.empty()) lo = hi = center.cast<float>();
  const double scale = std::max(static_cast<double>((hi - lo).maxCoeff()), 1e-30);
  HessianBuilder b((0.5f * (lo + hi)).cast<double>(), scale);
  const double inv2s2 = 1.0 / (2.0 * sigma * sigma);
  for (const auto& nb : neighbors) {
    const Eigen::Vector3d p = positions[nb.first].cast<double>();
    const double w = std::exp(-(p - center).squaredNorm() * inv2s2);
    b.Add(p, normals[nb.first].cast<double>(), w);
  }
  return b.Finish(scale);
}

SlippageAnalysis AnalyzeSlippageAt(const std::vector<Eigen::Vector3f>& positions,
                                   const std::vector<Eigen::Vector3f>& normals, const KdTree& tree,
                                   const Eigen::Vector3d& center, const SlippageOptions& options,
                                   std::vector<Neighbor>& scratch) {
  tree.Radius(center.cast<float>(), static_cast<float>(options.sigma * options.radius_sigmas), scratch);
  return AnalyzeSlippageNeighbors(positions, normals, scratch, center, options.sigma);
}

}  // namespace symscan
