#include "engine/io/mesh_ply_writer.h"

#include <cstring>
#include <sstream>

#include "engine/io/atomic_file.h"

namespace symscan {

namespace {

template <typename T>
void Put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

Status CheckLengths(const std::vector<MeshPlyIntProperty>& props, std::size_t count, const char* element) {
  for (const auto& p : props)
    if (p.values.size() != count)
      return InvalidArgumentError("WriteMeshPly: " + std::string(element) + " property " + p.name + " has " +
                                  std::to_string(p.values.size()) + " values for " + std::to_string(count) + " " +
                                  element + "s");
  return Status::Ok();
}

}  // namespace

Status WriteMeshPly(const std::string& path, const MeshPlyContent& c) {
  const std::size_t nv_mesh = c.mesh ? c.mesh->vertices.size() : 0;
  const std::size_t nf = c.mesh ? c.mesh->faces.size() : 0;
  const std::size_t ns = c.segments.size();
  SYMSCAN_RETURN_IF_ERROR(CheckLengths(c.face_properties, nf, "face"));
  SYMSCAN_RETURN_IF_ERROR(CheckLengths(c.segment_properties, ns, "edge"));
  if (c.mesh)
    for (std::size_t f = 0; f < nf; ++f)
      for (std::uint32_t v : c.mesh->faces[f])
        if (v >= nv_mesh) return InvalidArgumentError("WriteMeshPly: face " + std::to_string(f) + " refers to vertex " + std::to_string(v));
  const Eigen::Vector3d origin = c.mesh ? c.mesh->origin : c.origin;
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\n";
  for (const auto& comment : c.comments) h << "comment " << comment << "\n";
  h << "element vertex " << nv_mesh + 2 * ns << "\nproperty double x\nproperty double y\nproperty double z\n";
  if (nf > 0) {
    h << "element face " << nf << "\nproperty list uchar int vertex_indices\n";
    for (const auto& p : c.face_properties) h << "property int " << p.name << "\n";
  }
  if (ns > 0) {
    h << "element edge " << ns << "\nproperty int vertex1\nproperty int vertex2\n";
    for (const auto& p : c.segment_properties) h << "property int " << p.name << "\n";
  }
  h << "end_header\n";
  std::string body = h.str();
  body.reserve(body.size() + (nv_mesh + 2 * ns) * 24 + nf * 13 + ns * 8);
  auto put_point = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d a = origin + p;
    for (int d = 0; d < 3; ++d) Put(body, a[d]);
  };
  for (std::size_t v = 0; v < nv_mesh; ++v) put_point(c.mesh->vertices[v].cast<double>());
  for (const auto& s : c.segments) put_point(s[0]), put_point(s[1]);
  for (std::size_t f = 0; f < nf; ++f) {
    Put(body, static_cast<std::uint8_t>(3));
    for (std::uint32_t v : c.mesh->faces[f]) Put(body, static_cast<std::int32_t>(v));
    for (const auto& p : c.face_properties) Put(body, p.values[f]);
  }
  for (std::size_t s = 0; s < ns; ++s) {
    Put(body, static_cast<std::int32_t>(nv_mesh + 2 * s));
    Put(body, static_cast<std::int32_t>(nv_mesh + 2 * s + 1));
    for (const auto& p : c.segment_properties) Put(body, p.values[s]);
  }
  return WriteFileAtomically(path, body, "WriteMeshPly");
}

}  // namespace symscan
