#include "engine/reconstruction/symmetry_reconstruction.h"

#include <cmath>

#include "engine/preprocess/mls_projection.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

Status ReconstructionOptions::Validate() const {
  if (!(min_cooccurrence >= 0 && min_cooccurrence <= 1)) return InvalidArgumentError("ReconstructionOptions.min_cooccurrence must be in [0, 1]");
  if (!(support_radius_res > 0)) return InvalidArgumentError("ReconstructionOptions.support_radius_res must be > 0");
  if (!(mls_sigma_res > 0)) return InvalidArgumentError("ReconstructionOptions.mls_sigma_res must be > 0");
  return Status::Ok();
}

StatusOr<PointCloud> ReconstructBySymmetry(const PointCloud& cloud, const SymmetryDetection& detection,
                                           double epsilon_res, const ReconstructionOptions& o, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(o.Validate());
  if (!cloud.has_normals()) return FailedPreconditionError("ReconstructBySymmetry: the cloud has no normals");
  if (detection.point_symmetry.size() != cloud.size()) return InvalidArgumentError("ReconstructBySymmetry: labels do not match the cloud");
  PointCloud out;
  out.origin = cloud.origin;
  out.scanner_position = cloud.scanner_position;
  for (std::size_t p = 0; p < cloud.size(); ++p) {
    if (detection.point_symmetry[p] >= 0) continue;
    out.positions.push_back(cloud.positions[p]);
    out.normals.push_back(cloud.normals[p]);
  }
  const float radius = static_cast<float>(o.support_radius_res * epsilon_res);
  for (std::size_t s = 0; s < detection.symmetries.size(); ++s) {
    const DetectedSymmetry& sym = detection.symmetries[s];
    const std::size_t k = sym.instances.size();
    // All instances' points in urshape coordinates, and one tree per instance for the
    // co-occurrence test.
    std::vector<std::vector<Eigen::Vector3f>> per_instance(k);
    PointCloud merged;
    std::vector<std::uint32_t> source_instance;
    for (std::size_t p = 0; p < cloud.size(); ++p) {
      if (detection.point_symmetry[p] != static_cast<int>(s)) continue;
      const int i = detection.point_instance[p];
      const RigidTransform inv = sym.instances[static_cast<std::size_t>(i)].Inverse();
      const Eigen::Vector3f u = inv.Apply(cloud.positions[p].cast<double>()).cast<float>();
      per_instance[static_cast<std::size_t>(i)].push_back(u);
      merged.positions.push_back(u);
      merged.normals.push_back(inv.ApplyToVector(cloud.normals[p].cast<double>()).normalized().cast<float>());
      source_instance.push_back(static_cast<std::uint32_t>(i));
    }
    if (merged.empty()) continue;
    std::vector<std::unique_ptr<KdTree>> trees;
    for (const auto& pts : per_instance) trees.push_back(pts.empty() ? nullptr : std::make_unique<KdTree>(pts));
    PointCloud kept;
    std::vector<Neighbor> nb;
    for (std::size_t j = 0; j < merged.size(); ++j) {
      int support = 0;
      for (std::size_t i = 0; i < k; ++i) {
        if (!trees[i]) continue;
        trees[i]->Knn(merged.positions[j], 1, nb);
        if (!nb.empty() && nb[0].second <= radius * radius) ++support;
      }
      if (static_cast<double>(support) < o.min_cooccurrence * static_cast<double>(k)) continue;
      // Normals of mirrored instances were mapped into the urshape too; keep them consistent.
      kept.positions.push_back(merged.positions[j]);
      kept.normals.push_back(merged.normals[j]);
    }
    if (kept.size() < 10) continue;
    KdTree kt(kept.positions);
    SYMSCAN_ASSIGN_OR_RETURN(PointCloud smooth, MlsProject(kept, kt, {.sigma = o.mls_sigma_res * epsilon_res}, progress));
    for (std::size_t i = 0; i < k; ++i) {
      const RigidTransform& t = sym.instances[i];
      for (std::size_t j = 0; j < smooth.size(); ++j) {
        out.positions.push_back(t.Apply(smooth.positions[j].cast<double>()).cast<float>());
        out.normals.push_back(t.ApplyToVector(smooth.normals[j].cast<double>()).normalized().cast<float>());
      }
    }
    if (progress.was_interrupted()) return CancelledError("ReconstructBySymmetry: cancelled");
  }
  return out;
}

}  // namespace symscan
