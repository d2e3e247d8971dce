#include "tests/eval/mesh_copies.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>

#include <Eigen/Eigenvalues>

#include "tests/eval/triangle_bvh.h"

namespace symscan::eval {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// Welds vertices closer than `tolerance`: hash cells of that size, and each vertex joins the
// first earlier representative within tolerance in its 27 neighbouring cells.
std::vector<std::uint32_t> WeldVertices(const std::vector<Eigen::Vector3f>& vertices, double tolerance) {
  struct CellHash {
    std::size_t operator()(const std::array<std::int64_t, 3>& c) const {
      return static_cast<std::size_t>(c[0] * 73856093LL ^ c[1] * 19349663LL ^ c[2] * 83492791LL);
    }
  };
  std::unordered_map<std::array<std::int64_t, 3>, std::vector<std::uint32_t>, CellHash> cells;
  std::vector<std::uint32_t> weld(vertices.size());
  const double t2 = tolerance * tolerance;
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    const Vector3d p = vertices[v].cast<double>();
    const std::array<std::int64_t, 3> c = {static_cast<std::int64_t>(std::floor(p.x() / tolerance)),
                                           static_cast<std::int64_t>(std::floor(p.y() / tolerance)),
                                           static_cast<std::int64_t>(std::floor(p.z() / tolerance))};
    std::optional<std::uint32_t> found;
    for (int dx = -1; dx <= 1 && !found; ++dx) {
      for (int dy = -1; dy <= 1 && !found; ++dy) {
        for (int dz = -1; dz <= 1 && !found; ++dz) {
          const auto it = cells.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == cells.end()) continue;
          for (const std::uint32_t r : it->second) {
            if ((vertices[r].cast<double>() - p).squaredNorm() <= t2) {
              found = weld[r];
              break;
            }
          }
        }
      }
    }
    weld[v] = found ? *found : static_cast<std::uint32_t>(v);
    if (!found) cells[c].push_back(static_cast<std::uint32_t>(v));
  }
  return weld;
}

std::uint32_t Find(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

struct Component {
  std::vector<std::uint32_t> faces;     // into the input mesh
  std::vector<std::uint32_t> vertices;  // welded representatives (input vertex indices)
  double area = 0;
  Vector3d centroid = Vector3d::Zero();
  Vector3d eigenvalues = Vector3d::Zero();  // ascending
  Matrix3d frame = Matrix3d::Identity();    // eigenvectors as columns
  double radius = 0;                        // farthest vertex from the centroid
  double tolerance = 0;                     // match tolerance
  // For the closest-point test against this component, built when first needed.
  TriangleMesh submesh;
  std::unique_ptr<TriangleBvh> bvh;
};

// Area, area-weighted centroid and covariance of a component's surface. Per triangle,
// integral of x x^T over it = A / 12 (a a^T + b b^T + c c^T + s s^T) with s = a + b + c.
void ComputeMoments(const TriangleMesh& mesh, Component& c) {
  const Vector3d ref = mesh.vertices[mesh.faces[c.faces[0]][0]].cast<double>();
  double area = 0;
  Vector3d first = Vector3d::Zero();
  Matrix3d second = Matrix3d::Zero();
  for (const std::uint32_t f : c.faces) {
    const auto& t = mesh.faces[f];
    const Vector3d a = mesh.vertices[t[0]].cast<double>() - ref, b = mesh.vertices[t[1]].cast<double>() - ref,
                   d = mesh.vertices[t[2]].cast<double>() - ref;
    const double A = 0.5 * (b - a).cross(d - a).norm();
    const Vector3d s = a + b + d;
    area += A;
    first += A * s / 3.0;
    second += A / 12.0 * (a * a.transpose() + b * b.transpose() + d * d.transpose() + s * s.transpose());
  }
  c.area = area;
  if (!(area > 0)) return;
  const Vector3d mean = first / area;
  c.centroid = ref + mean;
  const Matrix3d cov = second / area - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eig(cov);
  c.eigenvalues = eig.eigenvalues();
  c.frame = eig.eigenvectors();
  for (const std::uint32_t v : c.vertices) {
    c.radius = std::max(c.radius, (mesh.vertices[v].cast<double>() - c.centroid).norm());
  }
}

const TriangleBvh& BvhOf(const TriangleMesh& mesh, Component& c) {
  if (!c.bvh) {
    std::unordered_map<std::uint32_t, std::uint32_t> index;
    for (const std::uint32_t f : c.faces) {
      std::array<std::uint32_t, 3> t{};
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t v = mesh.faces[f][static_cast<std::size_t>(k)];
        auto [it, inserted] = index.emplace(v, static_cast<std::uint32_t>(c.submesh.vertices.size()));
        if (inserted) c.submesh.vertices.push_back(mesh.vertices[v]);
        t[static_cast<std::size_t>(k)] = it->second;
      }
      c.submesh.faces.push_back(t);
    }
    c.bvh = std::make_unique<TriangleBvh>(c.submesh);
  }
  return *c.bvh;
}

bool InvariantsAgree(const Component& a, const Component& b, double tolerance) {
  if (a.faces.size() != b.faces.size() || a.vertices.size() != b.vertices.size()) return false;
  if (std::abs(a.area - b.area) > tolerance * std::max(a.area, b.area)) return false;
  const double scale = std::max(a.eigenvalues.z(), b.eigenvalues.z());
  for (int k = 0; k < 3; ++k) {
    if (std::abs(a.eigenvalues[k] - b.eigenvalues[k]) > 2 * tolerance * scale) return false;
  }
  return std::abs(a.radius - b.radius) <= std::max(a.tolerance, b.tolerance);
}

// Whether `map` carries every vertex of `from` within `tolerance` of the surface of `to`.
bool Carries(const TriangleMesh& mesh, const Component& from, const TriangleBvh& to, const RigidTransform& map,
             double tolerance) {
  for (const std::uint32_t v : from.vertices) {
    if (!to.Closest(map.Apply(mesh.vertices[v].cast<double>()), tolerance)) return false;
  }
  return true;
}

bool IsCopy(const TriangleMesh& mesh, Component& a, Component& b, const RigidTransform& a_to_b) {
  const double tolerance = std::max(a.tolerance, b.tolerance);
  return Carries(mesh, a, BvhOf(mesh, b), a_to_b, tolerance) &&
         Carries(mesh, b, BvhOf(mesh, a), a_to_b.Inverse(), tolerance);
}

// An orthonormal frame (columns) from two directions that are not parallel.
Matrix3d FrameOf(const Vector3d& u, const Vector3d& w) {
  Matrix3d f;
  f.col(0) = u.normalized();
  f.col(1) = (w - w.dot(f.col(0)) * f.col(0)).normalized();
  f.col(2) = f.col(0).cross(f.col(1));
  return f;
}

// A rigid map from a onto b, if one exists: the PCA frames first, then anchor frames.
std::optional<RigidTransform> FindCopyMap(const TriangleMesh& mesh, Component& a, Component& b,
                                          const MeshCopiesOptions& o) {
  for (int signs = 0; signs < 8; ++signs) {
    const Vector3d s((signs & 1) ? -1 : 1, (signs & 2) ? -1 : 1, (signs & 4) ? -1 : 1);
    const Matrix3d r = b.frame * s.asDiagonal() * a.frame.transpose();
    const RigidTransform map = RigidTransform::Orthonormalized(r, b.centroid - r * a.centroid);
    if (IsCopy(mesh, a, b, map)) return map;
  }
  const auto at = [&](std::uint32_t v) { return mesh.vertices[v].cast<double>(); };
  std::uint32_t p1 = a.vertices[0];
  for (const std::uint32_t v : a.vertices) {
    if ((at(v) - a.centroid).norm() > (at(p1) - a.centroid).norm()) p1 = v;
  }
  const Vector3d axis = (at(p1) - a.centroid).normalized();
  const auto off_axis = [&](std::uint32_t v) {
    const Vector3d d = at(v) - a.centroid;
    return (d - d.dot(axis) * axis).norm();
  };
  std::uint32_t p2 = a.vertices[0];
  for (const std::uint32_t v : a.vertices) {
    if (off_axis(v) > off_axis(p2)) p2 = v;
  }
  const double tolerance = std::max(a.tolerance, b.tolerance);
  if (off_axis(p2) < 10 * tolerance) return std::nullopt;  // collinear: no frame
  const double r1 = (at(p1) - a.centroid).norm(), r2 = (at(p2) - a.centroid).norm(), d12 = (at(p2) - at(p1)).norm();
  const Matrix3d fa = FrameOf(at(p1) - a.centroid, at(p2) - a.centroid);
  std::vector<std::uint32_t> q1s, q2s;
  for (const std::uint32_t v : b.vertices) {
    const double r = (at(v) - b.centroid).norm();
    if (std::abs(r - r1) <= tolerance) q1s.push_back(v);
    if (std::abs(r - r2) <= tolerance) q2s.push_back(v);
  }
  std::size_t trials = 0;
  for (const std::uint32_t q1 : q1s) {
    for (const std::uint32_t q2 : q2s) {
      if (std::abs((at(q2) - at(q1)).norm() - d12) > 2 * tolerance) continue;
      const Matrix3d fb = FrameOf(at(q1) - b.centroid, at(q2) - b.centroid);
      for (const double hand : {1.0, -1.0}) {
        if (++trials > o.max_anchor_trials) return std::nullopt;
        const Matrix3d r = fb * Vector3d(1, 1, hand).asDiagonal() * fa.transpose();
        const RigidTransform map = RigidTransform::Orthonormalized(r, b.centroid - r * a.centroid);
        if (IsCopy(mesh, a, b, map)) return map;
      }
    }
  }
  return std::nullopt;
}

}  // namespace

Status MeshCopiesOptions::Validate() const {
  if (!(weld_tolerance > 0 && weld_tolerance <= 0.01)) return InvalidArgumentError("MeshCopiesOptions.weld_tolerance must be in (0, 0.01]");
  if (!(match_tolerance > 0 && match_tolerance <= 0.1)) return InvalidArgumentError("MeshCopiesOptions.match_tolerance must be in (0, 0.1]");
  if (!(min_match_tolerance >= 0 && min_match_tolerance <= 0.01)) {
    return InvalidArgumentError("MeshCopiesOptions.min_match_tolerance must be in [0, 0.01]");
  }
  if (!(invariant_tolerance > 0 && invariant_tolerance <= 0.5)) {
    return InvalidArgumentError("MeshCopiesOptions.invariant_tolerance must be in (0, 0.5]");
  }
  if (max_anchor_trials < 1) return InvalidArgumentError("MeshCopiesOptions.max_anchor_trials must be >= 1");
  return Status::Ok();
}

StatusOr<MeshCopies> FindMeshCopies(const TriangleMesh& mesh, const MeshCopiesOptions& options) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (const std::uint32_t v : mesh.faces[f]) {
      if (v >= mesh.vertices.size()) {
        return InvalidArgumentError("FindMeshCopies: face " + std::to_string(f) + " indexes vertex " + std::to_string(v) +
                                    " of " + std::to_string(mesh.vertices.size()));
      }
    }
  }
  MeshCopies out;
  out.labelled.mesh = mesh;
  out.labelled.face_element.assign(mesh.faces.size(), -1);
  out.face_component.assign(mesh.faces.size(), -1);
  if (mesh.faces.empty()) return out;

  Vector3d lo = Vector3d::Constant(1e300), hi = Vector3d::Constant(-1e300);
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v.cast<double>());
    hi = hi.cwiseMax(v.cast<double>());
  }
  const double diagonal = std::max((hi - lo).norm(), 1e-30);
  const std::vector<std::uint32_t> weld = WeldVertices(mesh.vertices, options.weld_tolerance * diagonal);
  std::vector<std::uint32_t> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0u);
  for (const auto& t : mesh.faces) {
    const std::uint32_t a = Find(parent, weld[t[0]]);
    parent[Find(parent, weld[t[1]])] = a;
    parent[Find(parent, weld[t[2]])] = a;
  }
  std::unordered_map<std::uint32_t, int> root_component;
  std::vector<Component> comps;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const std::uint32_t root = Find(parent, weld[mesh.faces[f][0]]);
    auto [it, inserted] = root_component.emplace(root, static_cast<int>(comps.size()));
    if (inserted) comps.emplace_back();
    comps[static_cast<std::size_t>(it->second)].faces.push_back(static_cast<std::uint32_t>(f));
    out.face_component[f] = it->second;
  }
  out.components = comps.size();
  for (Component& c : comps) {
    std::vector<std::uint32_t> vs;
    for (const std::uint32_t f : c.faces) {
      for (const std::uint32_t v : mesh.faces[f]) vs.push_back(weld[v]);
    }
    std::sort(vs.begin(), vs.end());
    vs.erase(std::unique(vs.begin(), vs.end()), vs.end());
    c.vertices = std::move(vs);
    ComputeMoments(mesh, c);
    c.tolerance = std::max(options.match_tolerance * c.radius, options.min_match_tolerance * diagonal);
  }

  // Each component is compared with the first member of every group of its face and vertex
  // counts; it joins the first that it is a copy of.
  struct Group {
    std::size_t first;
    std::vector<std::pair<std::size_t, RigidTransform>> members;  // component, first -> it
  };
  std::vector<Group> groups;
  std::map<std::pair<std::size_t, std::size_t>, std::vector<std::size_t>> by_counts;
  for (std::size_t i = 0; i < comps.size(); ++i) {
    if (!(comps[i].area > 0)) continue;
    auto& candidates = by_counts[{comps[i].faces.size(), comps[i].vertices.size()}];
    bool joined = false;
    for (const std::size_t g : candidates) {
      Component& first = comps[groups[g].first];
      if (!InvariantsAgree(first, comps[i], options.invariant_tolerance)) continue;
      if (auto map = FindCopyMap(mesh, first, comps[i], options)) {
        groups[g].members.emplace_back(i, *map);
        joined = true;
        break;
      }
    }
    if (!joined) {
      candidates.push_back(groups.size());
      groups.push_back({i, {{i, RigidTransform()}}});
    }
  }
  for (const Group& g : groups) {
    if (g.members.size() < 2) continue;
    const Component& first = comps[g.first];
    const int type = out.labelled.AddType("copy of " + std::to_string(first.faces.size()) + " triangles");
    out.type_faces.push_back(first.faces.size());
    const RigidTransform frame = RigidTransform::Translation(first.centroid);
    for (const auto& [c, map] : g.members) {
      const int element = out.labelled.AddElement(type, map * frame);
      for (const std::uint32_t f : comps[c].faces) out.labelled.face_element[f] = element;
    }
  }
  return out;
}

}  // namespace symscan::eval
