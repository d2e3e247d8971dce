#include "engine/symmetry/feature_evidence.h"

#include "engine/symmetry/transform_constraint.h"

namespace symscan {

void KeepFeatureEvidence(const PointCloud& cloud, const std::vector<std::size_t>& feature_support, double epsilon_res,
                         const ValidationOptions& o, ValidatedSymmetry& out) {
  const std::size_t k = out.instances.size();
  const auto clear = [&] {
    out.instances.resize(1);
    out.instance_points.assign(1, 0);
    out.instance_blocks.resize(1);
    out.urshape_points.clear();
    out.point_instance = PointLabels();
    out.urshape_voxels = out.filled_voxels = 0;
  };
  if (out.feature_voxels < o.min_feature_voxels) {
    out.dropped_for_evidence = k - 1;
    clear();
    return;
  }
  if (o.min_feature_constraint > 0) {
    out.feature_constraint = TransformConstraint(cloud, out.urshape_points, epsilon_res);
    if (out.feature_constraint < o.min_feature_constraint) {
      out.dropped_for_evidence = k - 1;
      clear();
      return;
    }
  }
  std::vector<std::int32_t> remap(k, -1);
  std::vector<RigidTransform> instances;
  std::vector<std::size_t> points, blocks;
  for (std::size_t i = 0; i < k; ++i) {
    const bool keep = i == 0 || static_cast<double>(feature_support[i]) >= o.min_feature_support * static_cast<double>(out.feature_voxels);
    if (!keep) continue;
    remap[i] = static_cast<std::int32_t>(instances.size());
    instances.push_back(out.instances[i]);
    points.push_back(out.instance_points[i]);
    blocks.push_back(out.instance_blocks[i]);
  }
  out.dropped_for_evidence = k - instances.size();
  if (instances.size() == k) return;
  if (instances.size() < 2) {
    clear();
    return;
  }
  std::vector<std::pair<std::uint32_t, std::int32_t>> entries;
  for (std::size_t e = 0; e < out.point_instance.labelled(); ++e) {
    const std::int32_t to = remap[static_cast<std::size_t>(out.point_instance.labels()[e])];
    if (to >= 0) entries.emplace_back(out.point_instance.points()[e], to);
  }
  out.point_instance = PointLabels(cloud.size(), std::move(entries));
  out.instances = std::move(instances);
  out.instance_points = std::move(points);
  out.instance_blocks = std::move(blocks);
}

}  // namespace symscan
