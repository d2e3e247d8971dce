#include "engine/grammar/mesh_voxel_geometry.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <tuple>
#include <unordered_map>
#include <utility>

#include "engine/preprocess/mesh_parts.h"
#include "engine/spatial/closest_point.h"
#include "engine/spatial/sparse_voxel_grid.h"

namespace symscan {

Status MeshVoxelOptions::Validate() const {
  if (!(voxel_size > 0) || !std::isfinite(voxel_size))
    return InvalidArgumentError("MeshVoxelOptions.voxel_size must be finite and > 0, got " + std::to_string(voxel_size));
  SYMSCAN_RETURN_IF_ERROR(CheckRange("MeshVoxelOptions.crease_angle_deg", crease_angle_deg, 1e-9, 180 - 1e-9));
  if (!(sliver_ratio >= 0 && sliver_ratio < 1))
    return InvalidArgumentError("MeshVoxelOptions.sliver_ratio must be in [0, 1), got " + std::to_string(sliver_ratio));
  SYMSCAN_RETURN_IF_ERROR(CheckRange("MeshVoxelOptions.angle_tolerance_deg", angle_tolerance_deg, 1e-9, 10));
  if (!(offset_tolerance >= 0) || !std::isfinite(offset_tolerance))
    return InvalidArgumentError("MeshVoxelOptions.offset_tolerance must be finite and >= 0");
  if (max_voxels < 1) return InvalidArgumentError("MeshVoxelOptions.max_voxels must be >= 1");
  return Status::Ok();
}

struct MeshVoxelGeometry::Grid {
  explicit Grid(double voxel_size) : ids(voxel_size, -1) {}
  SparseVoxelGrid ids;
};

namespace {

struct VoxelKeyHash {
  std::size_t operator()(const Eigen::Vector3i& v) const {
    return static_cast<std::size_t>(v.x()) * 73856093u ^ static_cast<std::size_t>(v.y()) * 19349663u ^
           static_cast<std::size_t>(v.z()) * 83492791u;
  }
};

bool VoxelLess(const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
  return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
}

// Sample points on a triangle no further than `h` apart: rows parallel to the longest edge.
template <typename F>
void SampleTriangle(const std::array<Eigen::Vector3d, 3>& t, double h, F&& visit) {
  int base = 0;
  double longest = -1;
  for (int k = 0; k < 3; ++k) {
    const double l = (t[(k + 1) % 3] - t[k]).norm();
    if (l > longest) longest = l, base = k;
  }
  const Eigen::Vector3d& p0 = t[base];
  const Eigen::Vector3d& p1 = t[(base + 1) % 3];
  const Eigen::Vector3d& apex = t[(base + 2) % 3];
  const Eigen::Vector3d e = (p1 - p0) / std::max(longest, 1e-300);
  const double height = ((apex - p0) - e * e.dot(apex - p0)).norm();
  const int rows = std::max(1, static_cast<int>(std::ceil(height / h)));
  for (int k = 0; k <= rows; ++k) {
    const double s = static_cast<double>(k) / rows;
    const Eigen::Vector3d a = p0 + s * (apex - p0), b = p1 + s * (apex - p1);
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / h)));
    for (int j = 0; j <= n; ++j) visit(a + (b - a) * (static_cast<double>(j) / n));
  }
}

template <typename F>
void SampleSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double h, F&& visit) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / h)));
  for (int j = 0; j <= n; ++j) visit(a + (b - a) * (static_cast<double>(j) / n));
}

// Pairs (voxel, item) sorted by voxel, then item; duplicates removed.
struct VoxelItem {
  Eigen::Vector3i voxel;
  std::uint32_t item;
};

void SortUnique(std::vector<VoxelItem>& v) {
  std::sort(v.begin(), v.end(), [](const VoxelItem& a, const VoxelItem& b) {
    if (a.voxel != b.voxel) return VoxelLess(a.voxel, b.voxel);
    return a.item < b.item;
  });
  v.erase(std::unique(v.begin(), v.end(),
                      [](const VoxelItem& a, const VoxelItem& b) { return a.voxel == b.voxel && a.item == b.item; }),
          v.end());
}

bool SamePlane(const LocalPlane& a, const LocalPlane& b, double cos_tol, double tol) {
  return std::fabs(a.normal.dot(b.normal)) >= cos_tol && std::fabs(b.normal.dot(a.point - b.point)) <= tol;
}

bool SameLine(const LocalLine& a, const LocalLine& b, double cos_tol, double tol) {
  if (std::fabs(a.direction.dot(b.direction)) < cos_tol) return false;
  const Eigen::Vector3d d = a.point - b.point;
  return (d - b.direction * b.direction.dot(d)).norm() <= tol;
}

// Voxel indices stay within +-2^30 (Build refuses models beyond): a point mapped far outside
// the model clamps to a voxel nobody occupies.
constexpr double kMaxIndex = 1073741824.0;

Eigen::Vector3i VoxelIndex(const Eigen::Vector3d& p, double size) {
  const Eigen::Vector3d q = (p / size).array().floor().max(-kMaxIndex).min(kMaxIndex).matrix();
  if (!q.allFinite()) return Eigen::Vector3i::Constant(static_cast<int>(kMaxIndex));
  return q.cast<int>();
}

Status CheckMesh(const TriangleMesh& mesh) {
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (std::uint32_t v : mesh.faces[f])
      if (v >= mesh.vertices.size())
        return InvalidArgumentError("MeshVoxelGeometry: face " + std::to_string(f) + " refers to vertex " +
                                    std::to_string(v) + " of " + std::to_string(mesh.vertices.size()));
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (!mesh.vertices[v].allFinite())
      return InvalidArgumentError("MeshVoxelGeometry: vertex " + std::to_string(v) + " is not finite");
  return Status::Ok();
}

struct KeptTriangles {
  std::vector<std::array<Eigen::Vector3d, 3>> corners;
  std::vector<Eigen::Vector3d> normals;
  std::vector<std::array<std::uint32_t, 3>> faces;  // welded vertex ids
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  std::size_t degenerate = 0;
  double area = 0;
};

// Triangles without the zero-area ones and the slivers.
KeptTriangles KeepTriangles(const TriangleMesh& mesh, const std::vector<std::uint32_t>& weld, double sliver_ratio) {
  KeptTriangles out;
  for (const auto& face : mesh.faces) {
    std::array<Eigen::Vector3d, 3> t;
    for (int k = 0; k < 3; ++k) t[k] = mesh.vertices[face[k]].cast<double>();
    const Eigen::Vector3d n = (t[1] - t[0]).cross(t[2] - t[0]);
    const double longest = std::max({(t[1] - t[0]).norm(), (t[2] - t[1]).norm(), (t[0] - t[2]).norm()});
    const double area2 = n.norm();
    if (!(area2 > 0) || area2 / longest < sliver_ratio * longest) {
      ++out.degenerate;
      continue;
    }
    out.corners.push_back(t);
    out.normals.push_back(n / area2);
    out.faces.push_back({weld[face[0]], weld[face[1]], weld[face[2]]});
    out.area += 0.5 * area2;
    for (const auto& p : t) out.lo = out.lo.cwiseMin(p), out.hi = out.hi.cwiseMax(p);
  }
  return out;
}

// A feature edge, and for a border of a flat piece the in-plane direction away from its face
// (zero for creases and folds).
struct FeatureEdge {
  std::array<Eigen::Vector3d, 2> ends;
  Eigen::Vector3d outward = Eigen::Vector3d::Zero();
};

// Edges whose faces do not all lie in one plane (creases, folds, non-manifold branchings), and
// borders: edges whose coplanar faces all lie on one side of them. Faces on both sides of an
// edge in one plane (a seam, split or doubled triangles) make no feature. Deterministic order.
std::vector<FeatureEdge> FeatureEdges(const TriangleMesh& mesh, const KeptTriangles& kept, double crease_angle_deg) {
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> edge_faces;
  edge_faces.reserve(kept.faces.size() * 2);
  for (std::uint32_t f = 0; f < kept.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      std::uint32_t a = kept.faces[f][k], b = kept.faces[f][(k + 1) % 3];
      if (a > b) std::swap(a, b);
      edge_faces[(static_cast<std::uint64_t>(a) << 32) | b].push_back(f);
    }
  const double cos_crease = std::cos(crease_angle_deg * M_PI / 180.0);
  std::vector<std::pair<std::uint64_t, Eigen::Vector3d>> found;
  for (const auto& [key, faces] : edge_faces) {
    const Eigen::Vector3d a = mesh.vertices[key >> 32].cast<double>(), b = mesh.vertices[key & 0xffffffffu].cast<double>();
    const Eigen::Vector3d& n = kept.normals[faces[0]];
    // Unoriented, as planes compare: two coplanar faces of opposite winding are no crease.
    const bool flat = std::all_of(faces.begin(), faces.end(),
                                  [&](std::uint32_t f) { return std::fabs(n.dot(kept.normals[f])) >= cos_crease; });
    if (!flat) {
      found.emplace_back(key, Eigen::Vector3d::Zero());
      continue;
    }
    const Eigen::Vector3d across = n.cross(b - a).normalized();  // in the plane, across the edge
    bool left = false, right = false;
    for (std::uint32_t f : faces) {
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (const auto& c : kept.corners[f]) centroid += c / 3.0;
      (across.dot(centroid - a) > 0 ? left : right) = true;
    }
    if (left && right) continue;
    found.emplace_back(key, left ? Eigen::Vector3d(-across) : across);
  }
  std::sort(found.begin(), found.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<FeatureEdge> edges;
  for (const auto& [key, outward] : found)
    edges.push_back({{mesh.vertices[key >> 32].cast<double>(), mesh.vertices[key & 0xffffffffu].cast<double>()}, outward});
  return edges;
}

// (voxel, triangle) pairs of samples no further than voxel_size / 4 apart.
StatusOr<std::vector<VoxelItem>> SampleTriangles(const KeptTriangles& kept, const MeshVoxelOptions& options,
                                                 Progress& progress) {
  const double h = options.voxel_size / 4;
  std::vector<VoxelItem> items;
  for (std::uint32_t f = 0; f < kept.corners.size(); ++f) {
    std::vector<VoxelItem> local;
    SampleTriangle(kept.corners[f], h,
                   [&](const Eigen::Vector3d& p) { local.push_back({VoxelIndex(p, options.voxel_size), f}); });
    SortUnique(local);
    items.insert(items.end(), local.begin(), local.end());
    if (items.size() > 64 * options.max_voxels)
      return ResourceExhaustedError("MeshVoxelGeometry: more than " + std::to_string(64 * options.max_voxels) +
                                    " triangle-voxel pairs; use a larger voxel size");
    if ((f & 1023) == 0 && progress.was_interrupted(10 + static_cast<int>(50.0 * f / kept.corners.size())))
      return CancelledError("MeshVoxelGeometry: cancelled");
  }
  SortUnique(items);
  return items;
}

const std::array<Eigen::Vector3i, 26> kNeighbourOffsets = [] {
  std::array<Eigen::Vector3i, 26> out;
  int k = 0;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz)
        if (dx != 0 || dy != 0 || dz != 0) out[k++] = Eigen::Vector3i(dx, dy, dz);
  return out;
}();

// CSR lists over `n` voxels from (voxel id, item) pairs sorted by id.
void BuildCsr(const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs, std::size_t n,
              std::vector<std::size_t>& start, std::vector<std::uint32_t>& items) {
  start.assign(n + 1, 0);
  for (const auto& [id, item] : pairs) ++start[id + 1];
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  items.clear();
  items.reserve(pairs.size());
  for (const auto& [id, item] : pairs) items.push_back(item);
}

}  // namespace

MeshVoxelGeometry::MeshVoxelGeometry() = default;
MeshVoxelGeometry::~MeshVoxelGeometry() = default;
MeshVoxelGeometry::MeshVoxelGeometry(MeshVoxelGeometry&&) noexcept = default;
MeshVoxelGeometry& MeshVoxelGeometry::operator=(MeshVoxelGeometry&&) noexcept = default;

StatusOr<MeshVoxelGeometry> MeshVoxelGeometry::Build(const TriangleMesh& mesh, const MeshVoxelOptions& options,
                                                     Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  SYMSCAN_RETURN_IF_ERROR(CheckMesh(mesh));
  MeshVoxelGeometry g;
  g.voxel_size_ = options.voxel_size;
  g.angle_tolerance_ = options.angle_tolerance_deg * M_PI / 180.0;
  KeptTriangles kept = KeepTriangles(mesh, WeldVertices(mesh), options.sliver_ratio);
  g.stats_.degenerate = kept.degenerate;
  g.stats_.triangles = kept.corners.size();
  if (kept.corners.empty())
    return FailedPreconditionError("MeshVoxelGeometry: the mesh has no triangle of non-zero area (" +
                                   std::to_string(mesh.faces.size()) + " faces, " +
                                   std::to_string(kept.degenerate) + " zero-area or sliver)");
  const double reach = std::max(kept.lo.cwiseAbs().maxCoeff(), kept.hi.cwiseAbs().maxCoeff()) / options.voxel_size;
  if (!(reach < kMaxIndex / 2))
    return InvalidArgumentError("MeshVoxelGeometry: the mesh reaches " + std::to_string(reach) +
                                " voxels of " + std::to_string(options.voxel_size) +
                                " from its origin, beyond the grid's index range; use a larger r or a mesh origin near it");
  g.bbox_min_ = kept.lo;
  g.bbox_max_ = kept.hi;
  g.offset_tolerance_ = options.offset_tolerance > 0 ? options.offset_tolerance : 1e-5 * (kept.hi - kept.lo).norm();
  // A cheap bound before sampling: the surface area decides the number of voxels.
  const double estimate = kept.area / (options.voxel_size * options.voxel_size);
  if (estimate > static_cast<double>(options.max_voxels))
    return ResourceExhaustedError("MeshVoxelGeometry: the surface covers about " + std::to_string(estimate) +
                                  " voxels of " + std::to_string(options.voxel_size) + ", above max_voxels " +
                                  std::to_string(options.max_voxels) + "; use a larger voxel size (a larger r)");
  const std::vector<FeatureEdge> features = FeatureEdges(mesh, kept, options.crease_angle_deg);
  if (progress.was_interrupted(10)) return CancelledError("MeshVoxelGeometry: cancelled");
  SYMSCAN_ASSIGN_OR_RETURN(const std::vector<VoxelItem> tri_items, SampleTriangles(kept, options, progress));
  g.triangles_ = std::move(kept.corners);
  g.normals_ = std::move(kept.normals);
  for (const auto& it : tri_items)
    if (g.voxels_.empty() || g.voxels_.back() != it.voxel) g.voxels_.push_back(it.voxel);
  if (g.voxels_.size() > options.max_voxels)
    return ResourceExhaustedError("MeshVoxelGeometry: " + std::to_string(g.voxels_.size()) +
                                  " occupied voxels, above max_voxels " + std::to_string(options.max_voxels));
  g.stats_.voxels = g.voxels_.size();
  g.grid_ = std::make_unique<Grid>(options.voxel_size);
  for (std::size_t i = 0; i < g.voxels_.size(); ++i) g.grid_->ids.Set(g.voxels_[i], static_cast<std::int32_t>(i));
  // What passes through each occupied voxel. An edge sample in a voxel no triangle sample
  // reached (one the edge only grazes) is left out: Around() finds the edge from the next one.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> tri_pairs, edge_pairs;
  for (const auto& it : tri_items) tri_pairs.emplace_back(static_cast<std::uint32_t>(g.Find(it.voxel)), it.item);
  BuildCsr(tri_pairs, g.voxels_.size(), g.triangle_start_, g.voxel_triangles_);
  // A border that another face of the same plane continues across (a seam between pieces laid
  // over each other, a doubled triangle) is no border.
  for (const FeatureEdge& e : features)
    if (e.outward.isZero() || !g.ContinuesAcross(e.ends, e.outward)) g.edges_.push_back(e.ends);
  g.stats_.feature_edges = g.edges_.size();
  for (std::uint32_t e = 0; e < g.edges_.size(); ++e)
    SampleSegment(g.edges_[e][0], g.edges_[e][1], options.voxel_size / 4, [&](const Eigen::Vector3d& p) {
      const std::int64_t id = g.Find(g.IndexOf(p));
      if (id >= 0) edge_pairs.emplace_back(static_cast<std::uint32_t>(id), e);
    });
  std::sort(edge_pairs.begin(), edge_pairs.end());
  edge_pairs.erase(std::unique(edge_pairs.begin(), edge_pairs.end()), edge_pairs.end());
  BuildCsr(edge_pairs, g.voxels_.size(), g.edge_start_, g.voxel_edges_);
  // The 26-neighbourhood graph.
  g.neighbour_start_.assign(g.voxels_.size() + 1, 0);
  for (std::size_t i = 0; i < g.voxels_.size(); ++i) {
    for (const Eigen::Vector3i& d : kNeighbourOffsets) {
      const std::int64_t j = g.Find(g.voxels_[i] + d);
      if (j >= 0) g.neighbours_.push_back(static_cast<std::uint32_t>(j));
    }
    g.neighbour_start_[i + 1] = g.neighbours_.size();
    if ((i & 65535) == 0 && progress.was_interrupted(60 + static_cast<int>(40.0 * i / g.voxels_.size())))
      return CancelledError("MeshVoxelGeometry: cancelled");
  }
  return g;
}

bool MeshVoxelGeometry::ContinuesAcross(const std::array<Eigen::Vector3d, 2>& edge, const Eigen::Vector3d& outward) const {
  // A point just past the edge's midpoint, in its plane, on a triangle whose plane holds the
  // edge: the surface goes on.
  const Eigen::Vector3d q = 0.5 * (edge[0] + edge[1]) + outward * (0.05 * voxel_size_);
  const std::int64_t id = Find(IndexOf(q));
  if (id < 0) return false;
  for (std::size_t k = triangle_start_[id]; k < triangle_start_[id + 1]; ++k) {
    const auto& t = triangles_[voxel_triangles_[k]];
    if ((ClosestPointOnTriangle(q, t[0], t[1], t[2]) - q).norm() > offset_tolerance_) continue;
    const Eigen::Vector3d& n = normals_[voxel_triangles_[k]];
    if (std::fabs(n.dot(edge[0] - t[0])) <= offset_tolerance_ && std::fabs(n.dot(edge[1] - t[0])) <= offset_tolerance_)
      return true;
  }
  return false;
}

Eigen::Vector3d MeshVoxelGeometry::Center(std::size_t id) const {
  return (voxels_[id].cast<double>() + Eigen::Vector3d::Constant(0.5)) * voxel_size_;
}

Eigen::Vector3i MeshVoxelGeometry::IndexOf(const Eigen::Vector3d& p) const { return VoxelIndex(p, voxel_size_); }

std::int64_t MeshVoxelGeometry::Find(const Eigen::Vector3i& ijk) const {
  if (!grid_) return -1;
  return grid_->ids.Get(ijk);
}

LocalGeometry MeshVoxelGeometry::Around(const Eigen::Vector3d& p, double radius) const {
  LocalGeometry out;
  // Samples lie within eps_s / 4 of every surface point, so the voxels of the ball grown by
  // half a voxel hold every triangle and edge within `radius`.
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(radius + 0.5 * voxel_size_);
  const Eigen::Vector3i lo = IndexOf(p - margin), hi = IndexOf(p + margin);
  std::vector<std::uint32_t> tris, edges;
  for (int x = lo.x(); x <= hi.x(); ++x)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int z = lo.z(); z <= hi.z(); ++z) {
        const std::int64_t id = Find(Eigen::Vector3i(x, y, z));
        if (id < 0) continue;
        tris.insert(tris.end(), voxel_triangles_.begin() + triangle_start_[id],
                    voxel_triangles_.begin() + triangle_start_[id + 1]);
        edges.insert(edges.end(), voxel_edges_.begin() + edge_start_[id], voxel_edges_.begin() + edge_start_[id + 1]);
      }
  std::sort(tris.begin(), tris.end());
  tris.erase(std::unique(tris.begin(), tris.end()), tris.end());
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  const double r2 = radius * radius;
  const double cos_tol = std::cos(angle_tolerance_);
  for (std::uint32_t f : tris) {
    const auto& t = triangles_[f];
    if ((ClosestPointOnTriangle(p, t[0], t[1], t[2]) - p).squaredNorm() > r2) continue;
    const Eigen::Vector3d& n = normals_[f];
    LocalPlane plane{n, p - n * n.dot(p - t[0])};
    if (std::none_of(out.planes.begin(), out.planes.end(),
                     [&](const LocalPlane& q) { return SamePlane(plane, q, cos_tol, offset_tolerance_); }))
      out.planes.push_back(plane);
  }
  for (std::uint32_t e : edges) {
    const auto& s = edges_[e];
    if ((ClosestPointOnSegment(p, s[0], s[1]) - p).squaredNorm() > r2) continue;
    const Eigen::Vector3d d = (s[1] - s[0]).normalized();
    LocalLine line{s[0] + d * d.dot(p - s[0]), d};
    if (std::none_of(out.lines.begin(), out.lines.end(),
                     [&](const LocalLine& q) { return SameLine(line, q, cos_tol, offset_tolerance_); }))
      out.lines.push_back(line);
  }
  return out;
}

bool MeshVoxelGeometry::Covers(const LocalGeometry& a, const RigidTransform& T, const LocalGeometry& b) const {
  const double cos_tol = std::cos(angle_tolerance_);
  for (const LocalPlane& pa : a.planes) {
    const LocalPlane mapped{T.ApplyToVector(pa.normal), T.Apply(pa.point)};
    if (std::none_of(b.planes.begin(), b.planes.end(),
                     [&](const LocalPlane& q) { return SamePlane(mapped, q, cos_tol, offset_tolerance_); }))
      return false;
  }
  for (const LocalLine& la : a.lines) {
    const LocalLine mapped{T.Apply(la.point), T.ApplyToVector(la.direction)};
    if (std::none_of(b.lines.begin(), b.lines.end(),
                     [&](const LocalLine& q) { return SameLine(mapped, q, cos_tol, offset_tolerance_); }))
      return false;
  }
  return true;
}

double DefaultSimilarityRadius(const TriangleMesh& mesh) {
  if (mesh.vertices.empty()) return 0;
  Eigen::Vector3f lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const auto& v : mesh.vertices)
    if (v.allFinite()) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  return 0.016 * static_cast<double>((hi - lo).maxCoeff());
}

}  // namespace symscan
