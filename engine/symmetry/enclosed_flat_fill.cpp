// SymmetryGrower::FillEnclosedRegions (ValidationOptions::fill_max_ratio, beyond the thesis):
// flat regions that growth stopped at for being too far from non-flat geometry (a window
// pane) join the urshape when they are enclosed. A 6-connected flood from each seed over flat
// voxels that match is "open" (and dropped) when it reaches non-flat geometry outside the
// urshape, another instance's voxels, a region already found open, or grows beyond the limit.
#include <algorithm>

#include "engine/symmetry/symmetry_grower.h"

namespace symscan {

namespace {

enum : std::int32_t { kUnseen = 0, kMember = 1, kOpen = 2, kBoundary = 3 };

}  // namespace

Status SymmetryGrower::FloodRegion(const Eigen::Vector3i& seed, std::size_t max_region, double extent,
                                   const std::vector<Eigen::Vector3d>& centres, SparseVoxelGrid& fill) {
  static const int kSteps[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<Eigen::Vector3i> region;
  std::vector<Eigen::Vector3i> frontier(1, seed);
  fill.Set(seed, kMember);
  bool open = false;
  for (std::size_t head = 0; head < frontier.size() && !open; ++head) {
    SYMSCAN_RETURN_IF_ERROR(CheckInterrupted());
    const Eigen::Vector3i v = frontier[head];
    bool flat = false;
    const Verdict verdict = Evaluate(v, flat);
    if (verdict == Verdict::kClaimed ||
        (verdict == Verdict::kCollision && (centres[collided_[0]] - centres[collided_[1]]).norm() > extent)) {
      open = true;
      break;
    }
    if (verdict == Verdict::kCollision || verdict == Verdict::kNoGeometry || verdict == Verdict::kMismatch || !flat) {
      fill.Set(v, kBoundary);
      continue;
    }
    region.push_back(v);
    if (region.size() > max_region) {
      open = true;
      break;
    }
    for (const auto& st : kSteps) {
      const Eigen::Vector3i w = v + Eigen::Vector3i(st[0], st[1], st[2]);
      if (urshape_.Get(w) == 1) continue;
      const std::int32_t state = fill.Get(w);
      if (state == kOpen) {
        open = true;
        break;
      }
      if (state != kUnseen) continue;
      fill.Set(w, kMember);
      frontier.push_back(w);
    }
  }
  if (open) {
    for (const auto& v : frontier)
      if (fill.Get(v) == kMember) fill.Set(v, kOpen);
    return Status::Ok();
  }
  // In flood order, so where instances meet inside the region (a pane shared by a window and
  // its mirror image) each keeps the part nearer its own urshape.
  for (const auto& v : region) {
    bool flat = false;
    if (Evaluate(v, flat) != Verdict::kAccept) continue;  // a collision with the region's own mirror image
    SYMSCAN_RETURN_IF_ERROR(Accept(v, flat));
    ++out_.filled_voxels;
  }
  return Status::Ok();
}

Status SymmetryGrower::FillEnclosedRegions() {
  if (!(o_.fill_max_ratio > 0) || fill_seeds_.empty()) return Status::Ok();
  const auto max_region = static_cast<std::size_t>(o_.fill_max_ratio * static_cast<double>(out_.urshape_voxels));
  SparseVoxelGrid fill(cell_, kUnseen);
  // Where each instance sits: meeting an instance that sits where the colliding one does (a
  // window and its own mirror image) bounds a region; meeting one elsewhere (the next window
  // along the wall) means the region is the open surroundings between instances.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (auto j : out_.urshape_points) centroid += cloud_.positions[j].cast<double>();
  centroid /= static_cast<double>(std::max<std::size_t>(1, out_.urshape_points.size()));
  double extent = 0;
  for (auto j : out_.urshape_points) extent = std::max(extent, (cloud_.positions[j].cast<double>() - centroid).norm());
  std::vector<Eigen::Vector3d> centres(static_cast<std::size_t>(k_));
  for (int i = 0; i < k_; ++i) centres[i] = out_.instances[i].Apply(centroid);
  for (const Eigen::Vector3i& seed : fill_seeds_) {
    if (urshape_.Get(seed) == 1 || fill.Get(seed) != kUnseen) continue;
    SYMSCAN_RETURN_IF_ERROR(FloodRegion(seed, max_region, extent, centres, fill));
  }
  return Status::Ok();
}

}  // namespace symscan
