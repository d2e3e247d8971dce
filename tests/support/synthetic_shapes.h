// Synthetic shapes with known answers for tests and benchmarks: every sampler
// returns exact outward normals and adds optional Gaussian noise along the normal.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/triangle_mesh.h"

namespace symscan::testing {

struct SampleOptions {
  double spacing = 0.01;   // grid spacing of the jittered sampling
  double noise = 0;        // std. dev. of displacement along the normal
  double jitter = 0.1;     // tangential jitter in spacings
  std::uint64_t seed = 1;
};

PointCloud SamplePlane(double width, double height, const SampleOptions& o);
// Axis-aligned box [0,size] with all six faces.
PointCloud SampleBox(const Eigen::Vector3d& size, const SampleOptions& o);
// Cylinder of `radius` around z from 0 to `height`, with both caps when `capped`.
PointCloud SampleCylinder(double radius, double height, bool capped, const SampleOptions& o);
PointCloud SampleSphere(double radius, const SampleOptions& o);
// Helicoid x = u cos v, y = u sin v, z = pitch v / (2 pi), u in [r0, r1], v in [0, turns 2 pi].
PointCloud SampleHelicoid(double r0, double r1, double pitch, double turns, const SampleOptions& o);
// Surface of revolution around z: radius(z) = r0 (1 + a sin(2 pi z / period)), z in [0, height].
PointCloud SampleRevolution(double r0, double a, double period, double height, const SampleOptions& o);
// Triangulated axis-aligned box (12 triangles).
TriangleMesh BoxMesh(const Eigen::Vector3d& size);

// Adds Gaussian noise of std. dev. `sigma` along each point's normal.
void AddNormalNoise(PointCloud& cloud, double sigma, std::uint64_t seed);

}  // namespace symscan::testing
