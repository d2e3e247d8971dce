#include "engine/grammar/voxel_set_boundary_curves.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

namespace symscan {
namespace {

using Segment = std::array<Eigen::Vector3d, 2>;

Status CheckIds(const char* name, const std::vector<std::uint32_t>& ids, std::size_t size) {
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] >= size || (i > 0 && ids[i] <= ids[i - 1]))
      return InvalidArgumentError(std::string("VoxelSetBoundaryCurves: ") + name + " must be strictly ascending ids below " +
                                  std::to_string(size) + "; entry " + std::to_string(i) + " is " + std::to_string(ids[i]));
  return Status::Ok();
}

// The grid plane index a coordinate lies at or above, as MeshVoxelGeometry::IndexOf.
double Layer(double x, double voxel_size) { return std::floor(x / voxel_size); }

// Where segment pq meets coordinate `c` on `axis`, from its ends in lexicographic order, so
// that both triangles of an edge agree.
Eigen::Vector3d PointAt(const Eigen::Vector3d& p, const Eigen::Vector3d& q, int axis, double c) {
  const bool swapped = std::lexicographical_compare(q.data(), q.data() + 3, p.data(), p.data() + 3);
  const Eigen::Vector3d& from = swapped ? q : p;
  const Eigen::Vector3d& to = swapped ? p : q;
  const double span = to[axis] - from[axis];
  const double t = span == 0 ? 0.0 : std::clamp((c - from[axis]) / span, 0.0, 1.0);
  if (t == 0 || t == 1) return t == 0 ? from : to;
  Eigen::Vector3d x = from + t * (to - from);
  x[axis] = c;
  return x;
}

// The triangle's crossing of grid plane `k` on `axis`: the border between its points below
// the plane and those at or above it.
std::optional<Segment> PlaneCrossing(const std::array<Eigen::Vector3d, 3>& t, int axis, int k, double voxel_size) {
  std::array<bool, 3> above;
  for (int i = 0; i < 3; ++i) above[i] = Layer(t[i][axis], voxel_size) >= k;
  if (above[0] == above[1] && above[1] == above[2]) return std::nullopt;
  // The corner alone on its side, and the two edges from it.
  const int lone = above[0] == above[1] ? 2 : (above[0] == above[2] ? 1 : 0);
  const double c = k * voxel_size;
  return Segment{PointAt(t[lone], t[(lone + 1) % 3], axis, c), PointAt(t[lone], t[(lone + 2) % 3], axis, c)};
}

// The part of segment `s` in layer k of `axis` (the half-open slab of one voxel).
std::optional<Segment> ClipSegment(const Segment& s, int axis, int k, double voxel_size) {
  const double l0 = Layer(s[0][axis], voxel_size), l1 = Layer(s[1][axis], voxel_size);
  if ((l0 < k && l1 < k) || (l0 > k && l1 > k)) return std::nullopt;
  auto end = [&](int i, double layer) {
    if (layer == k) return s[i];
    return PointAt(s[0], s[1], axis, (layer < k ? k : k + 1.0) * voxel_size);
  };
  Segment out{end(0, l0), end(1, l1)};
  if (out[0] == out[1]) return std::nullopt;
  return out;
}

}  // namespace

StatusOr<std::vector<Segment>> VoxelSetBoundaryCurves(const TriangleMesh& mesh, const MeshVoxelGeometry& geometry,
                                                      const std::vector<std::uint32_t>& inside,
                                                      const std::vector<std::uint32_t>& outside) {
  if (mesh.faces.size() != geometry.stats().triangles + geometry.stats().degenerate)
    return InvalidArgumentError("VoxelSetBoundaryCurves: the mesh has " + std::to_string(mesh.faces.size()) +
                                " faces, the geometry was built from " +
                                std::to_string(geometry.stats().triangles + geometry.stats().degenerate));
  SYMSCAN_RETURN_IF_ERROR(CheckIds("inside", inside, geometry.size()));
  SYMSCAN_RETURN_IF_ERROR(CheckIds("outside", outside, geometry.size()));
  std::vector<std::uint8_t> is_outside(geometry.size(), 0);
  for (std::uint32_t v : outside) is_outside[v] = 1;
  for (std::uint32_t v : inside)
    if (is_outside[v])
      return InvalidArgumentError("VoxelSetBoundaryCurves: voxel " + std::to_string(v) + " is inside and outside");

  const double h = geometry.voxel_size();
  std::vector<Segment> curves;
  std::vector<std::uint32_t> candidates;
  for (std::uint32_t v : inside) {
    const Eigen::Vector3i ijk = geometry.voxel(v);
    candidates.clear();
    // A triangle with a part in v is listed there or in a 26-neighbour.
    auto add = [&](std::size_t id) {
      candidates.insert(candidates.end(), geometry.TrianglesBegin(id), geometry.TrianglesEnd(id));
    };
    add(v);
    for (const std::uint32_t* w = geometry.NeighboursBegin(v); w != geometry.NeighboursEnd(v); ++w) add(*w);
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    for (int axis = 0; axis < 3; ++axis)
      for (int step : {-1, 1}) {
        Eigen::Vector3i next = ijk;
        next[axis] += step;
        const std::int64_t w = geometry.Find(next);
        if (w < 0 || !is_outside[w]) continue;
        const int plane = step > 0 ? ijk[axis] + 1 : ijk[axis];
        const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        for (std::uint32_t t : candidates) {
          std::optional<Segment> s = PlaneCrossing(geometry.triangle(t), axis, plane, h);
          if (s) s = ClipSegment(*s, a1, ijk[a1], h);
          if (s) s = ClipSegment(*s, a2, ijk[a2], h);
          if (s) curves.push_back(*s);
        }
      }
  }
  return curves;
}

}  // namespace symscan
