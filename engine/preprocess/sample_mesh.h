// SampleMesh: turns a triangle mesh into a dense, uniform sample set (thesis 3.1): uniform
// random sampling by area, then Poisson-disc resampling at `spacing`. Each sample keeps the
// normal of the face it came from. The mesh itself stays available for exact geometry.
#pragma once

#include <cstdint>
#include <optional>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"

namespace symscan {

struct MeshSamplingOptions {
  // Poisson-disc radius (input units). Unset: chosen so that about `target_points` remain.
  std::optional<double> spacing;
  std::size_t target_points = 200000;  // used when `spacing` is unset; >= 100
  double oversampling = 4.0;           // random samples per final sample; >= 1
  std::size_t max_points = 50'000'000; // refuse spacings that would create more samples
  std::uint64_t seed = 1;
  Status Validate() const;
};

struct MeshSampling {
  PointCloud cloud;        // with normals; origin = mesh origin
  double spacing = 0;      // the Poisson-disc radius used
  double surface_area = 0;
  std::vector<std::uint32_t> faces;  // per sample, the face it lies on
};

StatusOr<MeshSampling> SampleMesh(const TriangleMesh& mesh, const MeshSamplingOptions& options = {},
                                  Progress& progress = NullProgress());

}  // namespace symscan
