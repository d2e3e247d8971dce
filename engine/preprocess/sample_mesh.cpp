#include "engine/preprocess/sample_mesh.h"

#include <cmath>
#include <random>

#include "engine/preprocess/poisson_disc_subsample.h"

namespace symscan {

Status MeshSamplingOptions::Validate() const {
  if (spacing && (!(*spacing > 0) || !std::isfinite(*spacing))) return InvalidArgumentError("MeshSamplingOptions.spacing must be > 0");
  if (target_points < 100) return InvalidArgumentError("MeshSamplingOptions.target_points must be >= 100");
  if (!(oversampling >= 1.0)) return InvalidArgumentError("MeshSamplingOptions.oversampling must be >= 1");
  return Status::Ok();
}

StatusOr<MeshSampling> SampleMesh(const TriangleMesh& mesh, const MeshSamplingOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (mesh.faces.empty()) return FailedPreconditionError("SampleMesh: the mesh has no faces");
  std::vector<double> cdf(mesh.faces.size());
  double area = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    area += 0.5 * static_cast<double>(mesh.FaceNormalScaled(f).norm());
    cdf[f] = area;
  }
  if (!(area > 0) || !std::isfinite(area)) return FailedPreconditionError("SampleMesh: the mesh has zero surface area");
  MeshSampling out;
  out.surface_area = area;
  // Dart throwing over a 4x oversampled set covers about 1.6 r^2 per kept sample (random
  // sequential packing of r/2 discs reaches ~55% coverage).
  out.spacing = options.spacing ? *options.spacing : std::sqrt(area / (1.6 * static_cast<double>(options.target_points)));
  const double expected = area / (1.6 * out.spacing * out.spacing);
  if (expected > static_cast<double>(options.max_points)) {
    return ResourceExhaustedError("SampleMesh: spacing " + std::to_string(out.spacing) + " would create about " +
                                  std::to_string(static_cast<long long>(expected)) + " samples, more than max_points");
  }
  // Oversample relative to the densest possible packing so the dart throwing saturates.
  const auto dense = static_cast<std::size_t>(std::ceil(area / (0.7 * out.spacing * out.spacing) * options.oversampling)) + 16;
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<Eigen::Vector3f> pts(dense), nrm(dense);
  std::vector<std::uint32_t> face(dense);
  for (std::size_t s = 0; s < dense; ++s) {
    const double r = u01(rng) * area;
    const std::size_t f = static_cast<std::size_t>(std::lower_bound(cdf.begin(), cdf.end(), r) - cdf.begin());
    face[s] = static_cast<std::uint32_t>(std::min(f, mesh.faces.size() - 1));
    const auto& t = mesh.faces[face[s]];
    double a = u01(rng), b = u01(rng);
    if (a + b > 1.0) a = 1.0 - a, b = 1.0 - b;
    const Eigen::Vector3f& v0 = mesh.vertices[t[0]];
    pts[s] = v0 + static_cast<float>(a) * (mesh.vertices[t[1]] - v0) + static_cast<float>(b) * (mesh.vertices[t[2]] - v0);
    nrm[s] = mesh.FaceNormalScaled(face[s]).normalized();
  }
  SYMSCAN_ASSIGN_OR_RETURN(auto keep, PoissonDiscSubsample(pts, {.radius = out.spacing, .seed = options.seed + 1}, progress));
  out.cloud.origin = mesh.origin;
  out.cloud.positions.reserve(keep.size());
  out.cloud.normals.reserve(keep.size());
  out.faces.reserve(keep.size());
  for (auto i : keep) {
    out.faces.push_back(face[i]);
    out.cloud.positions.push_back(pts[i]);
    out.cloud.normals.push_back(nrm[i]);
  }
  return out;
}

}  // namespace symscan
