#include "engine/spatial/sparse_voxel_grid.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>

#include <openvdb/openvdb.h>
#include <openvdb/tools/Morphology.h>

namespace symscan {
namespace {

std::once_flag g_init;

// Reads go through a per-thread cached ValueAccessor: a lookup near the previous one then skips
// the root node's map and the internal nodes. A grid's generation changes when nodes may be
// freed (dilation, erosion) and is never reused, so no cached accessor is read after the nodes
// it points to are gone. A few slots serve callers that alternate between grids.
std::atomic<std::uint64_t> g_generation{1};
// Not registered with the tree (IsSafe = false): the tree never touches it, so a grid can be
// destroyed while other threads still hold a stale one, which the generation keeps unread.
using ConstAccessor = openvdb::tree::ValueAccessor<const openvdb::Int32Tree, false>;
struct AccessorSlot {
  std::uint64_t generation = 0;
  std::unique_ptr<ConstAccessor> accessor;
};
constexpr int kAccessorSlots = 4;
struct AccessorCache {
  AccessorSlot slots[kAccessorSlots];
  int next = 0;
};
thread_local AccessorCache t_accessors;

openvdb::Coord ToCoord(const Eigen::Vector3i& v) { return openvdb::Coord(v.x(), v.y(), v.z()); }

}  // namespace

struct SparseVoxelGrid::Impl {
  openvdb::Int32Grid::Ptr grid;
  std::uint64_t generation = g_generation.fetch_add(1);
  void Touch() { generation = g_generation.fetch_add(1); }
  const ConstAccessor& Accessor() const {
    AccessorCache& cache = t_accessors;
    for (AccessorSlot& slot : cache.slots)
      if (slot.generation == generation) return *slot.accessor;
    AccessorSlot& slot = cache.slots[cache.next];
    cache.next = (cache.next + 1) % kAccessorSlots;
    slot.accessor = std::make_unique<ConstAccessor>(grid->constTree());
    slot.generation = generation;
    return *slot.accessor;
  }
};

SparseVoxelGrid::SparseVoxelGrid(double voxel_size, std::int32_t background)
    : voxel_size_(voxel_size), background_(background), impl_(std::make_unique<Impl>()) {
  std::call_once(g_init, [] { openvdb::initialize(); });
  impl_->grid = openvdb::Int32Grid::create(background);
}

SparseVoxelGrid::~SparseVoxelGrid() = default;
SparseVoxelGrid::SparseVoxelGrid(SparseVoxelGrid&&) noexcept = default;
SparseVoxelGrid& SparseVoxelGrid::operator=(SparseVoxelGrid&&) noexcept = default;

Eigen::Vector3i SparseVoxelGrid::IndexOf(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = p / voxel_size_;
  return Eigen::Vector3i(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                         static_cast<int>(std::floor(q.z())));
}

Eigen::Vector3d SparseVoxelGrid::CenterOf(const Eigen::Vector3i& ijk) const {
  return (ijk.cast<double>() + Eigen::Vector3d::Constant(0.5)) * voxel_size_;
}

std::int32_t SparseVoxelGrid::Get(const Eigen::Vector3i& ijk) const {
  return impl_->Accessor().getValue(ToCoord(ijk));
}

void SparseVoxelGrid::Set(const Eigen::Vector3i& ijk, std::int32_t value) {
  // Writes add nodes but never free one, so cached accessors stay valid.
  impl_->grid->tree().setValueOn(ToCoord(ijk), value);
}

bool SparseVoxelGrid::IsSet(const Eigen::Vector3i& ijk) const { return impl_->Accessor().isValueOn(ToCoord(ijk)); }

std::size_t SparseVoxelGrid::ActiveCount() const { return static_cast<std::size_t>(impl_->grid->activeVoxelCount()); }

std::vector<Eigen::Vector3i> SparseVoxelGrid::ActiveVoxels() const {
  std::vector<Eigen::Vector3i> out;
  out.reserve(ActiveCount());
  for (auto it = impl_->grid->cbeginValueOn(); it; ++it) {
    if (it.isVoxelValue()) {
      const openvdb::Coord c = it.getCoord();
      out.emplace_back(c.x(), c.y(), c.z());
    } else {
      openvdb::CoordBBox box;
      it.getBoundingBox(box);
      for (auto c = box.begin(); c; ++c) out.emplace_back((*c).x(), (*c).y(), (*c).z());
    }
  }
  std::sort(out.begin(), out.end(), [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  return out;
}

void SparseVoxelGrid::Dilate(int iterations, std::int32_t fill) {
  if (iterations <= 0) return;
  // Dilation activates neighbours with their current (background) value; give them `fill`.
  const auto before = impl_->grid->deepCopy();
  openvdb::tools::dilateActiveValues(impl_->grid->tree(), iterations, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                     openvdb::tools::IGNORE_TILES);
  for (auto it = impl_->grid->beginValueOn(); it; ++it)
    if (!before->tree().isValueOn(it.getCoord())) it.setValue(fill);
  impl_->Touch();
}

void SparseVoxelGrid::Erode(int iterations) {
  if (iterations <= 0) return;
  openvdb::tools::erodeActiveValues(impl_->grid->tree(), iterations, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                    openvdb::tools::IGNORE_TILES);
  // Erosion only switches voxels off; in a leaf that keeps active voxels they would still read
  // as their old value, and unset voxels must read as the background.
  for (auto it = impl_->grid->tree().beginValueOff(); it; ++it) it.setValue(background_);
  openvdb::tools::pruneInactive(impl_->grid->tree());
  impl_->Touch();
}

std::size_t SparseVoxelGrid::MemoryBytes() const { return static_cast<std::size_t>(impl_->grid->memUsage()); }

}  // namespace symscan
