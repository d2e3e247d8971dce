#include "engine/grammar/cut_mesh_by_voxels.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>

namespace symscan {

Status CutOptions::Validate() const {
  if (max_triangles < 1) return InvalidArgumentError("CutOptions.max_triangles must be >= 1");
  return Status::Ok();
}

namespace {

using Polygon = std::vector<Eigen::Vector3d>;

// The point of segment pq at coordinate `c` on `axis`. The ends are taken in lexicographic
// order, so the two pieces that share a segment compute the same bits.
Eigen::Vector3d Crossing(const Eigen::Vector3d& p, const Eigen::Vector3d& q, int axis, double c) {
  const bool flip = std::lexicographical_compare(q.data(), q.data() + 3, p.data(), p.data() + 3);
  const Eigen::Vector3d& a = flip ? q : p;
  const Eigen::Vector3d& b = flip ? p : q;
  const double d = b[axis] - a[axis];
  const double t = d != 0 ? std::clamp((c - a[axis]) / d, 0.0, 1.0) : 0.0;
  if (t == 0) return a;
  if (t == 1) return b;
  Eigen::Vector3d x = a + t * (b - a);
  x[axis] = c;
  return x;
}

// The part of convex polygon `in` in slab k of `axis` (the points IndexOf puts at k there),
// one Sutherland-Hodgman pass against both planes of the slab. Consecutive equal points are
// merged; fewer than three left means nothing.
void ClipToSlab(const Polygon& in, int axis, int k, double voxel_size, Polygon& out) {
  out.clear();
  const double lower = k * voxel_size, upper = (k + 1.0) * voxel_size;
  auto side = [&](const Eigen::Vector3d& p) {
    const double s = std::floor(p[axis] / voxel_size);  // as MeshVoxelGeometry::IndexOf
    return s < k ? -1 : (s > k ? 1 : 0);
  };
  const std::size_t n = in.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = in[i];
    const Eigen::Vector3d& q = in[(i + 1) % n];
    const int sp = side(p), sq = side(q);
    if (sp == 0) out.push_back(p);
    if (sp == sq) continue;
    if (sp != 0) out.push_back(Crossing(p, q, axis, sp < 0 ? lower : upper));  // entering
    if (sq != 0) out.push_back(Crossing(p, q, axis, sq < 0 ? lower : upper));  // leaving
  }
  out.erase(std::unique(out.begin(), out.end()), out.end());
  while (out.size() > 1 && out.front() == out.back()) out.pop_back();
  if (out.size() < 3) out.clear();
}

// Output vertices welded by the bit pattern of their single-precision coordinates.
class WeldedMesh {
 public:
  explicit WeldedMesh(const Eigen::Vector3d& origin) { mesh_.origin = origin; }
  std::size_t faces() const { return mesh_.faces.size(); }
  // Fan of a convex polygon from its first corner; triangles of zero area are left out.
  void AddFan(const Polygon& polygon) {
    std::uint32_t first = Vertex(polygon[0]), previous = Vertex(polygon[1]);
    for (std::size_t i = 2; i < polygon.size(); ++i) {
      const std::uint32_t next = Vertex(polygon[i]);
      const Eigen::Vector3d a = mesh_.vertices[first].cast<double>();
      const Eigen::Vector3d n = (mesh_.vertices[previous].cast<double>() - a)
                                    .cross(mesh_.vertices[next].cast<double>() - a);
      if (first != previous && previous != next && next != first && n.squaredNorm() > 0)
        mesh_.faces.push_back({first, previous, next});
      previous = next;
    }
  }
  TriangleMesh Take() { return std::move(mesh_); }

 private:
  struct KeyHash {
    std::size_t operator()(const std::array<std::uint32_t, 3>& k) const {
      return (static_cast<std::size_t>(k[0]) * 0x9E3779B97F4A7C15ull) ^ (static_cast<std::size_t>(k[1]) * 0xC2B2AE3Dull) ^
             (static_cast<std::size_t>(k[2]) << 21);
    }
  };
  std::uint32_t Vertex(const Eigen::Vector3d& p) {
    const Eigen::Vector3f f = p.cast<float>();
    std::array<std::uint32_t, 3> key;
    for (int d = 0; d < 3; ++d) {
      const float x = f[d] == 0 ? 0.0f : f[d];  // -0 and +0
      std::memcpy(&key[d], &x, sizeof(float));
    }
    const auto [it, added] = index_.emplace(key, static_cast<std::uint32_t>(mesh_.vertices.size()));
    if (added) mesh_.vertices.push_back(f);
    return it->second;
  }
  TriangleMesh mesh_;
  std::unordered_map<std::array<std::uint32_t, 3>, std::uint32_t, KeyHash> index_;
};

// A triangle and a grid cell it may have a part in.
struct Candidate {
  std::uint32_t triangle;
  Eigen::Vector3i cell;
  bool operator<(const Candidate& o) const {
    return std::tie(triangle, cell.x(), cell.y(), cell.z()) < std::tie(o.triangle, o.cell.x(), o.cell.y(), o.cell.z());
  }
  bool operator==(const Candidate& o) const { return triangle == o.triangle && cell == o.cell; }
};

// Every (triangle, cell) whose piece belongs to a selected voxel, sorted by triangle, then
// cell (x, y, z). A triangle with a part in a cell is listed in the cell's voxel or in an
// occupied 26-neighbour. A cell no sample reached (the surface only grazes it) is not a voxel
// of the geometry: its piece of triangle t belongs to the occupied 26-neighbour of lowest id
// that lists t, so that the voxels together still hold the whole surface.
std::vector<Candidate> CandidateCells(const MeshVoxelGeometry& geometry, const std::vector<std::uint32_t>& voxels,
                                      bool with_unoccupied) {
  std::vector<Candidate> out;
  auto lists = [&](std::int64_t id, std::uint32_t t) {
    return std::binary_search(geometry.TrianglesBegin(id), geometry.TrianglesEnd(id), t);
  };
  std::array<std::int64_t, 125> block;  // ids of the cells within 2 of the selected voxel
  auto at = [&](int dx, int dy, int dz) -> std::int64_t& { return block[(dx + 2) * 25 + (dy + 2) * 5 + dz + 2]; };
  for (std::uint32_t v : voxels) {
    const Eigen::Vector3i cell = geometry.voxel(v);
    const std::uint32_t* own_begin = geometry.TrianglesBegin(v);
    const std::uint32_t* own_end = geometry.TrianglesEnd(v);
    for (const std::uint32_t* t = own_begin; t != own_end; ++t) out.push_back({*t, cell});
    for (const std::uint32_t* w = geometry.NeighboursBegin(v); w != geometry.NeighboursEnd(v); ++w)
      for (const std::uint32_t* t = geometry.TrianglesBegin(*w); t != geometry.TrianglesEnd(*w); ++t)
        out.push_back({*t, cell});
    if (!with_unoccupied) continue;
    for (int dx = -2; dx <= 2; ++dx)
      for (int dy = -2; dy <= 2; ++dy)
        for (int dz = -2; dz <= 2; ++dz) at(dx, dy, dz) = geometry.Find(cell + Eigen::Vector3i(dx, dy, dz));
    std::vector<std::int64_t> before;  // occupied neighbours of an empty cell that come before v
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          if (at(dx, dy, dz) >= 0) continue;
          before.clear();
          for (int ex = -1; ex <= 1; ++ex)
            for (int ey = -1; ey <= 1; ++ey)
              for (int ez = -1; ez <= 1; ++ez) {
                const std::int64_t w = at(dx + ex, dy + ey, dz + ez);
                if (w >= 0 && w < v) before.push_back(w);
              }
          for (const std::uint32_t* t = own_begin; t != own_end; ++t)
            if (std::none_of(before.begin(), before.end(), [&](std::int64_t w) { return lists(w, *t); }))
              out.push_back({*t, cell + Eigen::Vector3i(dx, dy, dz)});
        }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace

StatusOr<TriangleMesh> CutMeshByVoxels(const TriangleMesh& mesh, const MeshVoxelGeometry& geometry,
                                       const std::vector<std::uint32_t>& voxels, const CutOptions& options,
                                       Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (mesh.faces.size() != geometry.stats().triangles + geometry.stats().degenerate)
    return InvalidArgumentError("CutMeshByVoxels: the mesh has " + std::to_string(mesh.faces.size()) +
                                " faces, the geometry was built from " +
                                std::to_string(geometry.stats().triangles + geometry.stats().degenerate));
  for (std::size_t i = 0; i < voxels.size(); ++i)
    if (voxels[i] >= geometry.size() || (i > 0 && voxels[i] <= voxels[i - 1]))
      return InvalidArgumentError("CutMeshByVoxels: voxel ids must be strictly ascending and below " +
                                  std::to_string(geometry.size()) + "; entry " + std::to_string(i) + " is " +
                                  std::to_string(voxels[i]));
  if (progress.was_interrupted(0)) return CancelledError("CutMeshByVoxels: cancelled");

  const std::vector<Candidate> pairs = CandidateCells(geometry, voxels, options.assign_unoccupied_cells);
  const double h = geometry.voxel_size();
  WeldedMesh out(mesh.origin);
  Polygon triangle(3), in_x, in_xy, in_xyz;
  for (std::size_t begin = 0, done = 0; begin < pairs.size(); ++done) {
    const std::uint32_t t = pairs[begin].triangle;
    std::size_t end = begin;
    while (end < pairs.size() && pairs[end].triangle == t) ++end;
    const auto& corners = geometry.triangle(t);
    std::copy(corners.begin(), corners.end(), triangle.begin());
    // One axis after the other, only in the slabs, columns and cells of its candidates.
    auto ijk = [&](std::size_t i) -> const Eigen::Vector3i& { return pairs[i].cell; };
    for (std::size_t bx = begin, ex; bx < end; bx = ex) {
      for (ex = bx; ex < end && ijk(ex).x() == ijk(bx).x();) ++ex;
      ClipToSlab(triangle, 0, ijk(bx).x(), h, in_x);
      if (in_x.empty()) continue;
      for (std::size_t by = bx, ey; by < ex; by = ey) {
        for (ey = by; ey < ex && ijk(ey).y() == ijk(by).y();) ++ey;
        ClipToSlab(in_x, 1, ijk(by).y(), h, in_xy);
        if (in_xy.empty()) continue;
        for (std::size_t bz = by; bz < ey; ++bz) {
          ClipToSlab(in_xy, 2, ijk(bz).z(), h, in_xyz);
          if (in_xyz.empty()) continue;
          if (out.faces() + in_xyz.size() - 2 > options.max_triangles)
            return ResourceExhaustedError("CutMeshByVoxels: the cut of " + std::to_string(voxels.size()) +
                                          " voxels has more than max_triangles " +
                                          std::to_string(options.max_triangles) +
                                          " triangles; cut fewer voxels at a time or use larger voxels");
          out.AddFan(in_xyz);
        }
      }
    }
    begin = end;
    if ((done & 255) == 0 && progress.was_interrupted(static_cast<int>(100.0 * begin / pairs.size())))
      return CancelledError("CutMeshByVoxels: cancelled");
  }
  return out.Take();
}

}  // namespace symscan
