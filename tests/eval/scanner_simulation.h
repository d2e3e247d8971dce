// SimulateScan: a terrestrial laser scanner simulation over a LabelledMesh. Each station casts
// rays on a regular azimuth/elevation grid towards the scene's bounds; a ray returns the
// nearest surface hit, so occlusion, density falling with range (1/r^2) and grazing-angle
// thinning come from the geometry. Returns are perturbed along the ray (range noise), dropped
// at random (more at grazing incidence) and inside random "hole" discs (missing data).
// Every point keeps the element of the face it hit and its noise-free position.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "tests/eval/labelled_mesh.h"

namespace symscan::eval {

struct ScannerOptions {
  std::vector<Eigen::Vector3d> stations;  // scanner positions, scene frame
  double angular_step = 0.002;            // radians between rays (both directions); > 0
  double range_noise = 0;                 // std. dev. of the range error along the ray (scene units)
  double dropout = 0.02;                  // probability that a return is lost, at normal incidence
  double max_incidence_deg = 85;          // no return beyond this angle to the surface normal
  int holes = 0;                          // missing-data discs, centred on random returns
  double hole_radius = 0.1;               // scene units
  double max_range = 1e30;
  std::uint64_t seed = 1;
};

struct SimulatedScan {
  PointCloud cloud;                  // positions relative to the origin of `mesh.mesh`; no normals
  std::vector<int> element;          // per point: element index, or -1 (background)
  std::vector<Eigen::Vector3f> true_position;  // the noise-free hit
  std::vector<int> station;          // which station saw it
};

SimulatedScan SimulateScan(const LabelledMesh& mesh, const ScannerOptions& options);

}  // namespace symscan::eval
