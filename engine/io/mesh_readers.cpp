#include "engine/io/mesh_readers.h"

#include <array>
#include <cstdint>
#include <cstring>
#include <unordered_map>
#include <vector>

#include "engine/io/byte_cursor.h"
#include "engine/io/point_sink.h"
#include "engine/io/text_cursor.h"

namespace symscan {
namespace {

using io_internal::TextCursor;

ScanData Finish(io_internal::PointSink& sink, std::vector<std::array<std::uint32_t, 3>> faces, std::string format,
                std::size_t declared) {
  ScanData out;
  out.format = std::move(format);
  out.declared_points = declared;
  out.dropped_non_finite = sink.dropped();
  out.source_index = sink.TakeSourceIndex();
  out.cloud = sink.TakeCloud();
  TriangleMesh mesh;
  mesh.origin = out.cloud.origin;
  mesh.vertices = out.cloud.positions;
  mesh.faces = std::move(faces);
  out.mesh = std::move(mesh);
  return out;
}

}  // namespace

StatusOr<ScanData> ReadObj(std::string_view data, const std::string& name, const ReadOptions& options) {
  const std::string R = "ReadObj";
  TextCursor text(data);
  io_internal::PointSink sink(options, R, name);
  sink.TrackIndexMap();
  std::vector<std::array<std::uint32_t, 3>> faces;
  std::vector<std::int64_t> poly;
  std::size_t vertices = 0;
  while (!text.at_end()) {
    const std::size_t line_no = text.line();
    TextCursor lc(text.Line());
    const auto kw = lc.Token();
    if (kw == "v") {
      double x[3];
      for (double& c : x)
        if (!io_internal::ParseDouble(lc.Token(), c))
          return InvalidArgumentError(R + ": malformed vertex on line " + std::to_string(line_no) + " of " + name);
      if (vertices >= options.max_points)
        return ResourceExhaustedError(R + ": " + name + " has more than max_points vertices");
      if (!sink.Add(vertices, Eigen::Vector3d(x[0], x[1], x[2]), nullptr, nullptr, nullptr)) return sink.status();
      ++vertices;
    } else if (kw == "f") {
      poly.clear();
      for (auto t = lc.Token(); !t.empty(); t = lc.Token()) {
        std::int64_t idx = 0;
        if (!io_internal::ParseInt(t.substr(0, t.find('/')), idx) || idx == 0)
          return InvalidArgumentError(R + ": malformed face on line " + std::to_string(line_no) + " of " + name);
        idx = idx < 0 ? static_cast<std::int64_t>(vertices) + idx : idx - 1;
        if (idx < 0 || idx >= static_cast<std::int64_t>(vertices))
          return InvalidArgumentError(R + ": face on line " + std::to_string(line_no) + " of " + name +
                                      " references a vertex not yet defined");
        poly.push_back(idx);
      }
      if (poly.size() < 3) return InvalidArgumentError(R + ": face with fewer than 3 vertices on line " + std::to_string(line_no) + " of " + name);
      for (std::size_t k = 2; k < poly.size(); ++k)
        faces.push_back({static_cast<std::uint32_t>(poly[0]), static_cast<std::uint32_t>(poly[k - 1]),
                         static_cast<std::uint32_t>(poly[k])});
      if (faces.size() > options.max_faces) return ResourceExhaustedError(R + ": " + name + " has more than max_faces faces");
    }
  }
  if (vertices == 0) return InvalidArgumentError(R + ": " + name + " has no vertices");
  SYMSCAN_RETURN_IF_ERROR(io_internal::RemapFaces(R, name, &sink.index_map(), vertices, faces));
  return Finish(sink, std::move(faces), "obj", vertices);
}

StatusOr<ScanData> ReadOff(std::string_view data, const std::string& name, const ReadOptions& options) {
  const std::string R = "ReadOff";
  TextCursor text(data);
  // Skip comment lines while reading the header tokens.
  auto token = [&]() -> std::string_view {
    for (;;) {
      auto t = text.Token();
      if (!t.empty() && t.front() == '#') {
        text.Line();
        continue;
      }
      return t;
    }
  };
  auto head = token();
  bool has_counts_in_head = false;
  std::uint64_t nv = 0, nf = 0, ne = 0;
  if (head != "OFF" && head != "COFF" && head != "NOFF") {
    if (head.size() > 3 && head.substr(0, 3) == "OFF" && io_internal::ParseInt(head.substr(3), nv)) has_counts_in_head = true;
    else return InvalidArgumentError(R + ": " + name + " does not start with 'OFF'");
  }
  const bool has_normals = head == "NOFF";
  const bool has_colors = head == "COFF";
  if (!has_counts_in_head && !io_internal::ParseInt(token(), nv))
    return InvalidArgumentError(R + ": bad vertex count in " + name);
  if (!io_internal::ParseInt(token(), nf) || !io_internal::ParseInt(token(), ne))
    return InvalidArgumentError(R + ": bad face or edge count in " + name);
  SYMSCAN_RETURN_IF_ERROR(io_internal::CheckDeclaredCount(R, name, "vertices", nv, options.max_points, data.size(), 6));
  SYMSCAN_RETURN_IF_ERROR(io_internal::CheckDeclaredCount(R, name, "faces", nf, options.max_faces, data.size(), 8));
  io_internal::PointSink sink(options, R, name);
  sink.TrackIndexMap();
  sink.Reserve(nv, has_normals, false, false);
  for (std::uint64_t i = 0; i < nv; ++i) {
    double x[6] = {0, 0, 0, 0, 0, 0};
    for (int c = 0; c < 3; ++c)
      if (!io_internal::ParseDouble(token(), x[c]))
        return DataLossError(R + ": " + name + " ends or is malformed in vertex " + std::to_string(i) + " of " + std::to_string(nv));
    if (has_normals)
      for (int c = 3; c < 6; ++c)
        if (!io_internal::ParseDouble(token(), x[c])) return DataLossError(R + ": malformed normal of vertex " + std::to_string(i) + " in " + name);
    if (has_colors) {
      // COFF: rest of the line holds the colour; skip it.
      text.Line();
    }
    Eigen::Vector3d n(x[3], x[4], x[5]);
    if (!sink.Add(i, Eigen::Vector3d(x[0], x[1], x[2]), has_normals ? &n : nullptr, nullptr, nullptr)) return sink.status();
  }
  std::vector<std::array<std::uint32_t, 3>> faces;
  faces.reserve(nf);
  std::vector<std::uint32_t> poly;
  for (std::uint64_t f = 0; f < nf; ++f) {
    std::uint32_t k = 0;
    if (!io_internal::ParseInt(token(), k) || k < 3 || k > 100000)
      return DataLossError(R + ": " + name + " ends or is malformed in face " + std::to_string(f) + " of " + std::to_string(nf));
    poly.resize(k);
    for (auto& v : poly)
      if (!io_internal::ParseInt(token(), v)) return DataLossError(R + ": malformed index in face " + std::to_string(f) + " of " + name);
    text.Line();  // per-face colours, if any
    for (std::size_t j = 2; j < poly.size(); ++j) faces.push_back({poly[0], poly[j - 1], poly[j]});
  }
  SYMSCAN_RETURN_IF_ERROR(io_internal::RemapFaces(R, name, &sink.index_map(), nv, faces));
  return Finish(sink, std::move(faces), "off", nv);
}

StatusOr<ScanData> ReadStl(std::string_view data, const std::string& name, const ReadOptions& options) {
  const std::string R = "ReadStl";
  std::vector<Eigen::Vector3d> corners;
  bool binary = true;
  std::uint32_t tri_count = 0;
  if (data.size() >= 84) {
    std::memcpy(&tri_count, data.data() + 80, 4);
    binary = static_cast<std::uint64_t>(tri_count) * 50 + 84 == data.size();
  } else {
    binary = false;
  }
  if (binary) {
    SYMSCAN_RETURN_IF_ERROR(io_internal::CheckDeclaredCount(R, name, "triangles", tri_count, options.max_faces, data.size() - 84, 50));
    corners.reserve(static_cast<std::size_t>(tri_count) * 3);
    for (std::uint32_t t = 0; t < tri_count; ++t) {
      const char* p = data.data() + 84 + static_cast<std::size_t>(t) * 50 + 12;
      for (int c = 0; c < 3; ++c) {
        const float* f = nullptr;
        float xyz[3];
        std::memcpy(xyz, p + 12 * c, 12);
        f = xyz;
        corners.emplace_back(f[0], f[1], f[2]);
      }
    }
  } else {
    if (data.substr(0, 5) != "solid") {
      if (data.size() >= 84) {
        return DataLossError(R + ": " + name + " looks binary but its size " + std::to_string(data.size()) +
                             " does not match 84 + 50 x " + std::to_string(tri_count) + " triangles (truncated or lying header)");
      }
      return InvalidArgumentError(R + ": " + name + " is neither ascii STL ('solid') nor a complete binary STL");
    }
    TextCursor text(data);
    for (auto t = text.Token(); !t.empty(); t = text.Token()) {
      if (t != "vertex") continue;
      double x[3];
      for (double& c : x)
        if (!io_internal::ParseDouble(text.Token(), c)) return InvalidArgumentError(R + ": malformed vertex near line " + std::to_string(text.line()) + " of " + name);
      corners.emplace_back(x[0], x[1], x[2]);
      if (corners.size() / 3 > options.max_faces) return ResourceExhaustedError(R + ": " + name + " has more than max_faces triangles");
    }
    if (corners.size() % 3 != 0) return DataLossError(R + ": " + name + " ends inside a facet (truncated)");
  }
  if (corners.empty()) return InvalidArgumentError(R + ": " + name + " has no triangles");
  // Weld identical corners so faces share vertices.
  struct Hash {
    std::size_t operator()(const Eigen::Vector3d& v) const {
      std::size_t h = 0;
      for (int i = 0; i < 3; ++i) {
        std::uint64_t b;
        const double d = v[i] == 0.0 ? 0.0 : v[i];
        std::memcpy(&b, &d, 8);
        h ^= std::hash<std::uint64_t>()(b) + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
      }
      return h;
    }
  };
  std::unordered_map<Eigen::Vector3d, std::uint32_t, Hash> weld;
  weld.reserve(corners.size() / 2);
  io_internal::PointSink sink(options, R, name);
  sink.TrackIndexMap();
  std::vector<std::uint32_t> corner_vertex(corners.size());
  std::uint32_t nv = 0;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    auto [it, inserted] = weld.try_emplace(corners[i], nv);
    if (inserted) {
      if (!sink.Add(nv, corners[i], nullptr, nullptr, nullptr)) return sink.status();
      ++nv;
    }
    corner_vertex[i] = it->second;
  }
  std::vector<std::array<std::uint32_t, 3>> faces(corners.size() / 3);
  for (std::size_t f = 0; f < faces.size(); ++f) faces[f] = {corner_vertex[3 * f], corner_vertex[3 * f + 1], corner_vertex[3 * f + 2]};
  SYMSCAN_RETURN_IF_ERROR(io_internal::RemapFaces(R, name, &sink.index_map(), nv, faces));
  return Finish(sink, std::move(faces), binary ? "stl/binary" : "stl/ascii", nv);
}

}  // namespace symscan
