#include "engine/preprocess/mesh_parts.h"

#include <cstring>
#include <unordered_map>

#include "engine/core/union_find.h"

namespace symscan {

namespace {

struct BitsHash {
  std::size_t operator()(const Eigen::Vector3i& v) const {
    return static_cast<std::size_t>(v.x()) * 73856093u ^ static_cast<std::size_t>(v.y()) * 19349663u ^
           static_cast<std::size_t>(v.z()) * 83492791u;
  }
};

}  // namespace

std::vector<std::uint32_t> WeldVertices(const TriangleMesh& mesh) {
  std::vector<std::uint32_t> weld(mesh.vertices.size());
  std::unordered_map<Eigen::Vector3i, std::uint32_t, BitsHash> at;  // bit patterns as keys
  at.reserve(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    Eigen::Vector3i key;
    for (int d = 0; d < 3; ++d) {
      float x = mesh.vertices[v][d];
      if (x == 0) x = 0;  // -0 and +0
      std::memcpy(&key[d], &x, sizeof(float));
    }
    weld[v] = at.emplace(key, static_cast<std::uint32_t>(v)).first->second;
  }
  return weld;
}

MeshParts FindMeshParts(const TriangleMesh& mesh) {
  MeshParts out;
  const std::size_t nv = mesh.vertices.size();
  const std::vector<std::uint32_t> weld = WeldVertices(mesh);
  UnionFind uf(nv);
  auto valid = [&](const std::array<std::uint32_t, 3>& f) { return f[0] < nv && f[1] < nv && f[2] < nv; };
  for (const auto& f : mesh.faces) {
    if (!valid(f)) continue;
    uf.Join(weld[f[0]], weld[f[1]]);
    uf.Join(weld[f[0]], weld[f[2]]);
  }
  std::vector<std::int32_t> id(nv, -1);
  out.face_part.assign(mesh.faces.size(), -1);
  for (std::size_t k = 0; k < mesh.faces.size(); ++k) {
    if (!valid(mesh.faces[k])) continue;
    const std::uint32_t root = uf.Find(weld[mesh.faces[k][0]]);
    if (id[root] < 0) id[root] = static_cast<std::int32_t>(out.count++);
    out.face_part[k] = id[root];
  }
  return out;
}

}  // namespace symscan
