#include "engine/analysis/mesh_feature_lines.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

namespace symscan {

Status MeshFeatureLineOptions::Validate() const {
  if (!(crease_angle_deg > 0 && crease_angle_deg < 180)) return InvalidArgumentError("MeshFeatureLineOptions.crease_angle_deg must be in (0, 180)");
  if (!(spacing > 0) || !std::isfinite(spacing)) return InvalidArgumentError("MeshFeatureLineOptions.spacing must be > 0");
  if (!(merge_angle_deg > 0 && merge_angle_deg < 30)) return InvalidArgumentError("MeshFeatureLineOptions.merge_angle_deg must be in (0, 30)");
  return Status::Ok();
}

namespace {

struct Segment {
  Eigen::Vector3d a, b;
  Eigen::Vector3d normal;  // mean of adjacent face normals
  float surface_curvature = 0;
};

// Moller-style triangle/triangle intersection segment via edge-plane clipping.
bool TriTriSegment(const Eigen::Vector3d* t0, const Eigen::Vector3d* t1, Eigen::Vector3d& pa, Eigen::Vector3d& pb) {
  auto clip = [](const Eigen::Vector3d* tri, const Eigen::Vector3d& n, double d, std::vector<Eigen::Vector3d>& pts) {
    double s[3];
    for (int i = 0; i < 3; ++i) s[i] = n.dot(tri[i]) - d;
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      if ((s[i] < 0 && s[j] > 0) || (s[i] > 0 && s[j] < 0)) pts.push_back(tri[i] + (s[i] / (s[i] - s[j])) * (tri[j] - tri[i]));
    }
    return pts.size() == 2;
  };
  const Eigen::Vector3d n0 = (t0[1] - t0[0]).cross(t0[2] - t0[0]), n1 = (t1[1] - t1[0]).cross(t1[2] - t1[0]);
  if (n0.norm() < 1e-20 || n1.norm() < 1e-20) return false;
  const Eigen::Vector3d u0 = n0.normalized(), u1 = n1.normalized();
  if (std::fabs(u0.dot(u1)) > 1 - 1e-9) return false;  // coplanar or parallel
  std::vector<Eigen::Vector3d> s0, s1;
  if (!clip(t0, u1, u1.dot(t1[0]), s0) || !clip(t1, u0, u0.dot(t0[0]), s1)) return false;
  // Both segments lie on the planes' intersection line; overlap them along its direction.
  const Eigen::Vector3d dir = u0.cross(u1).normalized();
  double a0 = dir.dot(s0[0]), a1 = dir.dot(s0[1]), b0 = dir.dot(s1[0]), b1 = dir.dot(s1[1]);
  if (a0 > a1) std::swap(a0, a1), std::swap(s0[0], s0[1]);
  if (b0 > b1) std::swap(b0, b1), std::swap(s1[0], s1[1]);
  const double lo = std::max(a0, b0), hi = std::min(a1, b1);
  if (hi - lo <= 1e-12) return false;
  const Eigen::Vector3d base = s0[0] - a0 * dir;
  pa = base + lo * dir;
  pb = base + hi * dir;
  return true;
}

}  // namespace

StatusOr<MeshFeatureLineResult> ExtractMeshFeatureLines(const TriangleMesh& mesh, const MeshFeatureLineOptions& options,
                                                        Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (mesh.faces.empty()) return FailedPreconditionError("ExtractMeshFeatureLines: the mesh has no faces");
  MeshFeatureLineResult out;
  const std::size_t nf = mesh.faces.size();
  std::vector<Eigen::Vector3d> fn(nf);
  std::vector<char> degenerate(nf, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    const Eigen::Vector3d n = mesh.FaceNormalScaled(f).cast<double>();
    degenerate[f] = n.norm() < 1e-12;  // zero-area triangles (thesis 5.2) are ignored
    fn[f] = degenerate[f] ? Eigen::Vector3d::Zero() : Eigen::Vector3d(n.normalized());
  }
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> edge_faces;
  edge_faces.reserve(nf * 2);
  for (std::uint32_t f = 0; f < nf; ++f) {
    if (degenerate[f]) continue;
    for (int k = 0; k < 3; ++k) {
      std::uint32_t a = mesh.faces[f][k], b = mesh.faces[f][(k + 1) % 3];
      if (a > b) std::swap(a, b);
      edge_faces[(static_cast<std::uint64_t>(a) << 32) | b].push_back(f);
    }
  }
  const double cos_crease = std::cos(options.crease_angle_deg * M_PI / 180.0);
  std::vector<Segment> segs;
  for (const auto& [key, faces] : edge_faces) {
    const auto a = static_cast<std::uint32_t>(key >> 32), b = static_cast<std::uint32_t>(key & 0xffffffffu);
    Segment s{mesh.vertices[a].cast<double>(), mesh.vertices[b].cast<double>(), Eigen::Vector3d::Zero(), 0.0f};
    if (faces.size() == 1) {
      s.normal = fn[faces[0]];
      ++out.border_edges;
    } else if (faces.size() == 2) {
      const double c = fn[faces[0]].dot(fn[faces[1]]);
      if (c > cos_crease) continue;
      s.normal = (fn[faces[0]] + fn[faces[1]]).normalized();
      if (!s.normal.allFinite()) s.normal = fn[faces[0]];
      // Convex (+) or concave (-): does the second face bend away from the first's normal?
      const auto& f1 = mesh.faces[faces[1]];
      std::uint32_t opp = f1[0] + f1[1] + f1[2] - a - b;
      const double side = fn[faces[0]].dot(mesh.vertices[opp].cast<double>() - s.a);
      const double angle = std::acos(std::clamp(c, -1.0, 1.0));
      s.surface_curvature = static_cast<float>((side < 0 ? 1.0 : -1.0) * angle / (2.0 * options.spacing));
      ++out.crease_edges;
    } else {
      continue;  // non-manifold edge
    }
    segs.push_back(s);
  }
  if (progress.was_interrupted(30)) return CancelledError("ExtractMeshFeatureLines: cancelled");
  if (options.intersections) {
    // Candidate pairs from a uniform grid over triangle bounding boxes.
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
    for (const auto& v : mesh.vertices) lo = lo.cwiseMin(v.cast<double>()), hi = hi.cwiseMax(v.cast<double>());
    const double cell = std::max((hi - lo).maxCoeff() / std::cbrt(static_cast<double>(nf)) * 2.0, 1e-9);
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
    auto cidx = [&](double x, int d) { return static_cast<std::int64_t>(std::floor((x - lo[d]) / cell)); };
    auto key3 = [](std::int64_t x, std::int64_t y, std::int64_t z) {
      return (static_cast<std::uint64_t>(x & 0x1fffff) << 42) | (static_cast<std::uint64_t>(y & 0x1fffff) << 21) | static_cast<std::uint64_t>(z & 0x1fffff);
    };
    for (std::uint32_t f = 0; f < nf; ++f) {
      if (degenerate[f]) continue;
      Eigen::Vector3d a = Eigen::Vector3d::Constant(1e300), b = Eigen::Vector3d::Constant(-1e300);
      for (int k = 0; k < 3; ++k) a = a.cwiseMin(mesh.vertices[mesh.faces[f][k]].cast<double>()), b = b.cwiseMax(mesh.vertices[mesh.faces[f][k]].cast<double>());
      for (auto x = cidx(a.x(), 0); x <= cidx(b.x(), 0); ++x)
        for (auto y = cidx(a.y(), 1); y <= cidx(b.y(), 1); ++y)
          for (auto z = cidx(a.z(), 2); z <= cidx(b.z(), 2); ++z) grid[key3(x, y, z)].push_back(f);
    }
    std::map<std::pair<std::uint32_t, std::uint32_t>, bool> tested;
    for (const auto& [k, list] : grid) {
      if (list.size() > 2000) continue;  // pathological cell; skip rather than go quadratic
      for (std::size_t i = 0; i < list.size(); ++i)
        for (std::size_t j = i + 1; j < list.size(); ++j) {
          const std::uint32_t f = list[i], g = list[j];
          const auto& A = mesh.faces[f];
          const auto& B = mesh.faces[g];
          bool shares = false;
          for (int p = 0; p < 3; ++p)
            for (int q = 0; q < 3; ++q) shares = shares || A[p] == B[q];
          if (shares || !tested.emplace(std::make_pair(std::min(f, g), std::max(f, g)), true).second) continue;
          Eigen::Vector3d ta[3], tb[3];
          for (int p = 0; p < 3; ++p) ta[p] = mesh.vertices[A[p]].cast<double>(), tb[p] = mesh.vertices[B[p]].cast<double>();
          Eigen::Vector3d pa, pb;
          if (TriTriSegment(ta, tb, pa, pb)) {
            segs.push_back({pa, pb, (fn[f] + fn[g]).normalized(), 0.0f});
            ++out.intersection_segments;
          }
        }
    }
  }
  if (progress.was_interrupted(60)) return CancelledError("ExtractMeshFeatureLines: cancelled");
  // Merge collinear touching segments into runs (greedy chaining on shared endpoints).
  const double cos_merge = std::cos(options.merge_angle_deg * M_PI / 180.0);
  const double snap = options.spacing * 1e-3;
  auto pkey = [&](const Eigen::Vector3d& p) {
    return std::make_tuple(std::llround(p.x() / snap), std::llround(p.y() / snap), std::llround(p.z() / snap));
  };
  std::map<std::tuple<long long, long long, long long>, std::vector<std::size_t>> at;
  for (std::size_t i = 0; i < segs.size(); ++i) at[pkey(segs[i].a)].push_back(i), at[pkey(segs[i].b)].push_back(i);
  std::vector<char> used(segs.size(), 0);
  for (std::size_t i = 0; i < segs.size(); ++i) {
    if (used[i]) continue;
    used[i] = 1;
    Eigen::Vector3d a = segs[i].a, b = segs[i].b;
    const Eigen::Vector3d dir = (b - a).normalized();
    Eigen::Vector3d nsum = segs[i].normal;
    double len_sum = (b - a).norm(), hsum = segs[i].surface_curvature * len_sum;
    for (int end = 0; end < 2; ++end) {
      for (bool grew = true; grew;) {
        grew = false;
        const Eigen::Vector3d& tip = end == 0 ? b : a;
        for (std::size_t j : at[pkey(tip)]) {
          if (used[j]) continue;
          const Segment& s = segs[j];
          const Eigen::Vector3d d = (s.b - s.a).normalized();
          if (std::fabs(d.dot(dir)) < cos_merge || s.normal.dot(segs[i].normal) < cos_merge) continue;
          const Eigen::Vector3d other = pkey(s.a) == pkey(tip) ? s.b : s.a;
          (end == 0 ? b : a) = other;
          used[j] = 1;
          nsum += s.normal;
          const double l = (s.b - s.a).norm();
          hsum += s.surface_curvature * l;
          len_sum += l;
          grew = true;
          break;
        }
      }
    }
    ++out.runs;
    const double len = (b - a).norm();
    const Eigen::Vector3d t = (b - a).normalized();
    Eigen::Vector3d n = nsum - t * t.dot(nsum);
    if (n.norm() < 1e-12) n = t.unitOrthogonal();
    n.normalize();
    const int count = std::max(1, static_cast<int>(std::floor(len / options.spacing)));
    for (int k = 0; k < count; ++k) {
      LineSample ls;
      ls.position = (a + (len * (k + 0.5) / count) * t).cast<float>();
      ls.tangent = t.cast<float>();
      ls.normal = n.cast<float>();
      ls.surface_curvature = static_cast<float>(hsum / std::max(len_sum, 1e-300));
      ls.strength = 1.0f;
      out.samples.push_back(ls);
    }
  }
  return out;
}

}  // namespace symscan
