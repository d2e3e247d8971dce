#include "engine/io/ply_reader.h"

#include <array>
#include <cstdint>
#include <cstring>
#include <optional>
#include <vector>

#include "engine/io/byte_cursor.h"
#include "engine/io/point_sink.h"
#include "engine/io/text_cursor.h"

namespace symscan {
namespace {

using io_internal::ByteCursor;
using io_internal::TextCursor;

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64, kInvalid };

PlyType ParseType(std::string_view t) {
  if (t == "char" || t == "int8") return PlyType::kInt8;
  if (t == "uchar" || t == "uint8") return PlyType::kUint8;
  if (t == "short" || t == "int16") return PlyType::kInt16;
  if (t == "ushort" || t == "uint16") return PlyType::kUint16;
  if (t == "int" || t == "int32") return PlyType::kInt32;
  if (t == "uint" || t == "uint32") return PlyType::kUint32;
  if (t == "float" || t == "float32") return PlyType::kFloat32;
  if (t == "double" || t == "float64") return PlyType::kFloat64;
  return PlyType::kInvalid;
}

std::size_t TypeSize(PlyType t) {
  switch (t) {
    case PlyType::kInt8: case PlyType::kUint8: return 1;
    case PlyType::kInt16: case PlyType::kUint16: return 2;
    case PlyType::kInt32: case PlyType::kUint32: case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
    case PlyType::kInvalid: return 0;
  }
  return 0;
}

struct Property {
  std::string name;
  PlyType type = PlyType::kInvalid;
  bool is_list = false;
  PlyType count_type = PlyType::kInvalid;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
};

enum class Format { kAscii, kBinaryLe, kBinaryBe };

// Reads one binary scalar as double; false when the data ends.
bool ReadBinary(ByteCursor& c, PlyType t, bool be, double& out) {
  switch (t) {
    case PlyType::kInt8: { std::int8_t v; if (!c.Read(v, be)) return false; out = v; return true; }
    case PlyType::kUint8: { std::uint8_t v; if (!c.Read(v, be)) return false; out = v; return true; }
    case PlyType::kInt16: { std::int16_t v; if (!c.Read(v, be)) return false; out = v; return true; }
    case PlyType::kUint16: { std::uint16_t v; if (!c.Read(v, be)) return false; out = v; return true; }
    case PlyType::kInt32: { std::int32_t v; if (!c.Read(v, be)) return false; out = v; return true; }
    case PlyType::kUint32: { std::uint32_t v; if (!c.Read(v, be)) return false; out = v; return true; }
    case PlyType::kFloat32: { float v; if (!c.Read(v, be)) return false; out = v; return true; }
    case PlyType::kFloat64: { double v; if (!c.Read(v, be)) return false; out = v; return true; }
    case PlyType::kInvalid: return false;
  }
  return false;
}

// Abstracts ascii vs binary value streams.
class ValueReader {
 public:
  ValueReader(Format f, const char* b, const char* e) : format_(f), bin_(b, e), text_(b, e) {}
  bool Next(PlyType t, double& out) {
    if (format_ == Format::kAscii) return io_internal::ParseDouble(text_.Token(), out);
    return ReadBinary(bin_, t, format_ == Format::kBinaryBe, out);
  }
  std::size_t remaining() const {
    return format_ == Format::kAscii ? 0 : bin_.remaining();
  }

 private:
  Format format_;
  ByteCursor bin_;
  TextCursor text_;
};

int FindProperty(const Element& e, std::initializer_list<const char*> names) {
  for (const char* n : names)
    for (std::size_t i = 0; i < e.properties.size(); ++i)
      if (!e.properties[i].is_list && e.properties[i].name == n) return static_cast<int>(i);
  return -1;
}

std::size_t MinRecordBytes(const Element& e, Format f) {
  std::size_t bytes = 0;
  for (const auto& p : e.properties) {
    if (f == Format::kAscii) bytes += 2;  // a digit and a separator at the least
    else bytes += p.is_list ? TypeSize(p.count_type) : TypeSize(p.type);
  }
  return bytes;
}

// What the header says, and where the body starts.
struct PlyHeader {
  Format format = Format::kAscii;
  std::vector<Element> elements;
  std::optional<Eigen::Vector3d> file_origin, file_scanner;  // absolute coordinates
  const char* body = nullptr;
};

// "property [list COUNT] TYPE NAME", appended to the last element.
Status ParseProperty(TextCursor& lc, std::vector<Element>& elements, const std::string& R, const std::string& name) {
  if (elements.empty()) return InvalidArgumentError(R + ": property before any element in " + name);
  Property p;
  auto t = lc.Token();
  if (t == "list") {
    p.is_list = true;
    p.count_type = ParseType(lc.Token());
    p.type = ParseType(lc.Token());
    if (p.count_type == PlyType::kInvalid || p.count_type == PlyType::kFloat32 || p.count_type == PlyType::kFloat64) {
      return InvalidArgumentError(R + ": bad list count type in " + name);
    }
  } else {
    p.type = ParseType(t);
  }
  if (p.type == PlyType::kInvalid) return InvalidArgumentError(R + ": unknown property type in " + name);
  p.name = std::string(lc.Token());
  elements.back().properties.push_back(std::move(p));
  return Status::Ok();
}

StatusOr<PlyHeader> ParsePlyHeader(std::string_view data, const std::string& R, const std::string& name) {
  TextCursor header(data);
  if (header.Line() != "ply") return InvalidArgumentError(R + ": " + name + " does not start with 'ply'");
  if (data.find("end_header") == std::string_view::npos) {
    return DataLossError(R + ": " + name + " has no end_header (truncated header)");
  }
  PlyHeader h;
  bool have_format = false;
  bool ended = false;
  while (!header.at_end()) {
    const std::string_view line = header.Line();
    TextCursor lc(line);
    const std::string_view kw = lc.Token();
    if (kw == "comment") {
      // Files written by symscan carry "comment origin X Y Z" (coordinates are relative to
      // it) and "comment scanner X Y Z" (absolute scanner position).
      const std::string_view what = lc.Token();
      Eigen::Vector3d v;
      bool ok = what == "origin" || what == "scanner";
      for (int k = 0; k < 3 && ok; ++k) ok = io_internal::ParseDouble(lc.Token(), v[k]);
      if (ok && v.allFinite()) (what == "origin" ? h.file_origin : h.file_scanner) = v;
      continue;
    }
    if (kw.empty() || kw == "obj_info") continue;
    if (kw == "format") {
      const auto f = lc.Token();
      if (f == "ascii") h.format = Format::kAscii;
      else if (f == "binary_little_endian") h.format = Format::kBinaryLe;
      else if (f == "binary_big_endian") h.format = Format::kBinaryBe;
      else return InvalidArgumentError(R + ": unknown format '" + std::string(f) + "' in " + name);
      have_format = true;
    } else if (kw == "element") {
      Element e;
      e.name = std::string(lc.Token());
      if (!io_internal::ParseInt(lc.Token(), e.count)) {
        return InvalidArgumentError(R + ": bad count for element '" + e.name + "' in " + name);
      }
      h.elements.push_back(std::move(e));
    } else if (kw == "property") {
      SYMSCAN_RETURN_IF_ERROR(ParseProperty(lc, h.elements, R, name));
    } else if (kw == "end_header") {
      ended = true;
      break;
    } else {
      return InvalidArgumentError(R + ": unexpected header line '" + std::string(line.substr(0, 60)) + "' in " + name);
    }
  }
  if (!ended) return DataLossError(R + ": " + name + " has no end_header (truncated header)");
  if (!have_format) return InvalidArgumentError(R + ": " + name + " has no format line");
  h.body = header.data();
  return h;
}

// The vertex properties the reader uses (-1 when absent; normals and colours only when all
// three components are there) and the other scalar properties kept as extra columns.
struct VertexColumns {
  int x = -1, y = -1, z = -1, nx = -1, ny = -1, nz = -1, intensity = -1, r = -1, g = -1, b = -1;
  std::vector<std::size_t> extra;  // property indices, in order
};

StatusOr<VertexColumns> FindVertexColumns(const Element& e, bool keep_extra, const std::string& R, const std::string& name) {
  VertexColumns v;
  v.x = FindProperty(e, {"x"});
  v.y = FindProperty(e, {"y"});
  v.z = FindProperty(e, {"z"});
  if (v.x < 0 || v.y < 0 || v.z < 0) return InvalidArgumentError(R + ": vertex element of " + name + " lacks x, y or z");
  v.nx = FindProperty(e, {"nx", "normal_x"});
  v.ny = FindProperty(e, {"ny", "normal_y"});
  v.nz = FindProperty(e, {"nz", "normal_z"});
  v.intensity = FindProperty(e, {"intensity", "scalar_intensity", "scalar_Intensity"});
  v.r = FindProperty(e, {"red", "diffuse_red", "r"});
  v.g = FindProperty(e, {"green", "diffuse_green", "g"});
  v.b = FindProperty(e, {"blue", "diffuse_blue", "b"});
  if (!(v.nx >= 0 && v.ny >= 0 && v.nz >= 0)) v.nx = -1;
  if (!(v.r >= 0 && v.g >= 0 && v.b >= 0)) v.r = -1;
  if (keep_extra) {
    for (std::size_t pi = 0; pi < e.properties.size(); ++pi) {
      const int q = static_cast<int>(pi);
      if (e.properties[pi].is_list || q == v.x || q == v.y || q == v.z || q == v.nx || q == v.ny || q == v.nz ||
          q == v.intensity || (v.r >= 0 && (q == v.r || q == v.g || q == v.b)))
        continue;
      v.extra.push_back(pi);
    }
  }
  return v;
}

// One list property: its values, triangulated as a fan into `faces` when it is the face list.
Status ReadList(ValueReader& values, const Property& p, const Element& e, std::uint64_t r, bool is_face_list,
                std::vector<std::uint32_t>& poly, std::vector<std::array<std::uint32_t, 3>>& faces, const std::string& R,
                const std::string& name) {
  double cnt = 0;
  if (!values.Next(p.count_type, cnt) || cnt < 0 || cnt > 1e6) {
    return DataLossError(R + ": bad or missing list length in " + e.name + " record " + std::to_string(r) + " of " + name);
  }
  const auto n = static_cast<std::size_t>(cnt);
  if (is_face_list) poly.clear();
  for (std::size_t k = 0; k < n; ++k) {
    double v = 0;
    if (!values.Next(p.type, v)) {
      return DataLossError(R + ": " + name + " ends inside list of " + e.name + " record " + std::to_string(r));
    }
    if (!is_face_list) continue;
    if (!(v >= 0 && v < 4294967295.0)) {
      return InvalidArgumentError(R + ": negative or huge vertex index in face " + std::to_string(r) + " of " + name);
    }
    poly.push_back(static_cast<std::uint32_t>(v));
  }
  if (is_face_list) {
    for (std::size_t k = 2; k < poly.size(); ++k) faces.push_back({poly[0], poly[k - 1], poly[k]});
  }
  return Status::Ok();
}

// Everything read from the body.
struct PlyBody {
  std::vector<std::array<std::uint32_t, 3>> faces;
  bool has_faces = false;
  std::size_t vertex_records = 0;
};

// Reads one element's records: vertices go into the sink (and their extra columns into
// `out`), faces into `body`, other elements are read past.
Status ReadElement(const Element& e, ValueReader& values, const ReadOptions& options, const Eigen::Vector3d& add_origin,
                   io_internal::PointSink& sink, ScanData& out, PlyBody& body, const std::string& R, const std::string& name) {
  const bool is_vertex = e.name == "vertex";
  const bool is_face = e.name == "face";
  VertexColumns v;
  std::size_t first_extra = out.extra_properties.size();
  if (is_vertex) {
    SYMSCAN_ASSIGN_OR_RETURN(v, FindVertexColumns(e, options.keep_extra_properties, R, name));
    sink.Reserve(e.count, v.nx >= 0, v.intensity >= 0, v.r >= 0);
    for (std::size_t pi : v.extra) out.extra_properties.emplace_back(e.properties[pi].name, std::vector<float>());
    sink.TrackIndexMap();
    out.declared_points = e.count;
  }
  int face_list = -1;
  if (is_face) {
    for (std::size_t i = 0; i < e.properties.size(); ++i)
      if (e.properties[i].is_list && (e.properties[i].name == "vertex_indices" || e.properties[i].name == "vertex_index"))
        face_list = static_cast<int>(i);
    body.has_faces = face_list >= 0;
    if (body.has_faces) body.faces.reserve(e.count);
  }
  std::vector<double> rec(e.properties.size(), 0.0);
  std::vector<std::uint32_t> poly;
  for (std::uint64_t r = 0; r < e.count; ++r) {
    for (std::size_t pi = 0; pi < e.properties.size(); ++pi) {
      const Property& p = e.properties[pi];
      if (p.is_list) {
        SYMSCAN_RETURN_IF_ERROR(ReadList(values, p, e, r, static_cast<int>(pi) == face_list, poly, body.faces, R, name));
      } else if (!values.Next(p.type, rec[pi])) {
        return DataLossError(R + ": " + name + " ends inside " + e.name + " record " + std::to_string(r) + " of " +
                             std::to_string(e.count) + " (truncated or malformed)");
      }
    }
    if (!is_vertex) continue;
    const Eigen::Vector3d xyz = Eigen::Vector3d(rec[v.x], rec[v.y], rec[v.z]) + add_origin;
    Eigen::Vector3d n;
    float inten = 0;
    std::array<std::uint8_t, 3> col{};
    if (v.nx >= 0) n = Eigen::Vector3d(rec[v.nx], rec[v.ny], rec[v.nz]);
    if (v.intensity >= 0) inten = static_cast<float>(rec[v.intensity]);
    if (v.r >= 0) {
      auto to8 = [](double x) { return static_cast<std::uint8_t>(std::clamp(x, 0.0, 255.0)); };
      col = {to8(rec[v.r]), to8(rec[v.g]), to8(rec[v.b])};
    }
    const std::size_t before = sink.dropped();
    if (!sink.Add(r, xyz, v.nx >= 0 ? &n : nullptr, v.intensity >= 0 ? &inten : nullptr, v.r >= 0 ? &col : nullptr)) {
      return sink.status();
    }
    if (sink.dropped() == before)
      for (std::size_t x = 0; x < v.extra.size(); ++x)
        out.extra_properties[first_extra + x].second.push_back(static_cast<float>(rec[v.extra[x]]));
    ++body.vertex_records;
  }
  return Status::Ok();
}

}  // namespace

StatusOr<ScanData> ReadPly(std::string_view data, const std::string& name, const ReadOptions& options) {
  const std::string R = "ReadPly";
  SYMSCAN_ASSIGN_OR_RETURN(const PlyHeader h, ParsePlyHeader(data, R, name));
  const char* end = data.data() + data.size();
  ValueReader values(h.format, h.body, end);
  ScanData out;
  out.format = std::string("ply/") + (h.format == Format::kAscii       ? "ascii"
                                      : h.format == Format::kBinaryLe ? "binary_little_endian"
                                                                       : "binary_big_endian");
  ReadOptions sink_options = options;
  if (h.file_origin && !options.origin) sink_options.origin = *h.file_origin;
  io_internal::PointSink sink(sink_options, R, name);
  const Eigen::Vector3d add_origin = h.file_origin.value_or(Eigen::Vector3d::Zero());
  const std::uint64_t body_bytes = static_cast<std::uint64_t>(end - h.body);
  // Counts are checked against all the bytes left, so a lying header fails before allocating.
  for (const Element& e : h.elements) {
    const bool is_vertex = e.name == "vertex";
    const bool is_face = e.name == "face";
    SYMSCAN_RETURN_IF_ERROR(io_internal::CheckDeclaredCount(
        R, name, (e.name + " records").c_str(), e.count,
        is_face ? options.max_faces : is_vertex ? options.max_points : UINT64_MAX, body_bytes,
        std::max<std::size_t>(1, MinRecordBytes(e, h.format))));
  }
  PlyBody body;
  for (const Element& e : h.elements) SYMSCAN_RETURN_IF_ERROR(ReadElement(e, values, options, add_origin, sink, out, body, R, name));
  out.dropped_non_finite = sink.dropped();
  out.source_index = sink.TakeSourceIndex();
  if (body.has_faces) {
    SYMSCAN_RETURN_IF_ERROR(io_internal::RemapFaces(R, name, &sink.index_map(), body.vertex_records, body.faces));
  }
  out.cloud = sink.TakeCloud();
  if (h.file_scanner) out.cloud.scanner_position = *h.file_scanner - out.cloud.origin;
  if (body.has_faces && !body.faces.empty()) {
    TriangleMesh mesh;
    mesh.origin = out.cloud.origin;
    mesh.vertices = out.cloud.positions;
    mesh.faces = std::move(body.faces);
    out.mesh = std::move(mesh);
  }
  return out;
}

}  // namespace symscan
