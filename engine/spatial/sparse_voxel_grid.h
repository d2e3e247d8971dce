// SparseVoxelGrid: a sparse int32 voxel grid (OpenVDB Int32Grid inside; this header stays
// free of OpenVDB so only one translation unit pays its compile cost). Unset voxels read as
// `background`. Used for urshape masks and instance occupancy (thesis 4.4), where a dense
// array or a map of voxels would not scale to a city block.
//
// Thread safety: concurrent const calls are safe; writes need exclusive access.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

namespace symscan {

class SparseVoxelGrid {
 public:
  SparseVoxelGrid(double voxel_size, std::int32_t background);
  ~SparseVoxelGrid();
  SparseVoxelGrid(SparseVoxelGrid&&) noexcept;
  SparseVoxelGrid& operator=(SparseVoxelGrid&&) noexcept;

  double voxel_size() const { return voxel_size_; }
  std::int32_t background() const { return background_; }
  // Index of the voxel containing `p` (voxel ijk spans [ijk, ijk+1) * voxel_size).
  Eigen::Vector3i IndexOf(const Eigen::Vector3d& p) const;
  Eigen::Vector3d CenterOf(const Eigen::Vector3i& ijk) const;

  std::int32_t Get(const Eigen::Vector3i& ijk) const;
  void Set(const Eigen::Vector3i& ijk, std::int32_t value);
  bool IsSet(const Eigen::Vector3i& ijk) const;
  std::size_t ActiveCount() const;
  std::vector<Eigen::Vector3i> ActiveVoxels() const;  // in a deterministic (sorted) order
  // Morphological dilation / erosion of the active set by `iterations` voxels (26-neighbour
  // dilation fills new voxels with `fill`).
  void Dilate(int iterations, std::int32_t fill);
  void Erode(int iterations);
  std::size_t MemoryBytes() const;

 private:
  double voxel_size_;
  std::int32_t background_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace symscan
