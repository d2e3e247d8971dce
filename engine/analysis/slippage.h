// Slippage analysis (thesis section 2.2, eq. 2.1; Gelfand and Guibas 2004).
//
// For points p_i with normals n_i and weights w_i, the point-to-plane self-alignment Hessian is
//   C = sum_i w_i [c_i; n_i] [c_i; n_i]^T,  c_i = p_i x n_i   (6x6, eq. 2.1)
// computed after normalising the region to a unit bounding box centred at the origin (thesis
// 3.1), so rotations and translations are weighted alike. Eigenvectors with (near) zero
// eigenvalues are the slippable motions: infinitesimal rigid motions that map the surface onto
// itself. Reusable by keypoints, feature lines, docking sites and deformation.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

// An infinitesimal rigid motion as a velocity field v(x) = rotation x (x - center) + translation,
// in the input's units (rotation in rad per unit parameter, translation in length units).
struct SlippableMotion {
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // velocity at `center`
  Eigen::Vector3d center = Eigen::Vector3d::Zero();

  Eigen::Vector3d VelocityAt(const Eigen::Vector3d& x) const { return rotation.cross(x - center) + translation; }
  // Curvature of the path traced by x: |rotation| / |velocity| (0 for a pure translation).
  double CurvatureAt(const Eigen::Vector3d& x) const;
};

struct SlippageAnalysis {
  // Ascending: eigenvalues(0) = lambda_1 <= ... <= eigenvalues(5) (the thesis' 4.2.1 order).
  Eigen::Matrix<double, 6, 1> eigenvalues = Eigen::Matrix<double, 6, 1>::Zero();
  // Column i belongs to eigenvalues(i); rows 0-2 rotation, 3-5 translation, unit norm, in the
  // normalised frame x_local = (x - center) / scale.
  Eigen::Matrix<double, 6, 6> eigenvectors = Eigen::Matrix<double, 6, 6>::Identity();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double scale = 1;
  double total_weight = 0;
  std::size_t point_count = 0;

  // Eigenvector i as a motion in input units.
  SlippableMotion Motion(int i) const;
  // lambda_i / lambda_6, in [0, 1] (0 = perfectly slippable).
  double RelativeEigenvalue(int i) const;
  // Number of eigenvalues with lambda_i / lambda_6 below `threshold`.
  int SlippableCount(double threshold) const;
};

// Core maths on explicit points/normals/weights (weights may be empty = all 1). Needs >= 1 point.
SlippageAnalysis AnalyzeSlippage(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                                 const std::vector<double>& weights = {});

struct SlippageOptions {
  double sigma = 0;            // Gaussian window std. dev. (input units); > 0
  double radius_sigmas = 2.0;  // window truncation radius in sigmas (thesis 3.1 uses 2); [1, 5]
  Status Validate() const;
};

// Windowed analysis around `center` over a cloud with normals, using `tree` for the
// neighbourhood. `scratch` is reused between calls to avoid allocation.
SlippageAnalysis AnalyzeSlippageAt(const std::vector<Eigen::Vector3f>& positions,
                                   const std::vector<Eigen::Vector3f>& normals, const KdTree& tree,
                                   const Eigen::Vector3d& center, const SlippageOptions& options,
                                   std::vector<Neighbor>& scratch);

// Same, over an explicit neighbour list (already gathered by the caller).
SlippageAnalysis AnalyzeSlippageNeighbors(const std::vector<Eigen::Vector3f>& positions,
                                          const std::vector<Eigen::Vector3f>& normals,
                                          const std::vector<Neighbor>& neighbors, const Eigen::Vector3d& center,
                                          double sigma);

}  // namespace symscan
