#include "engine/io/pcd_reader.h"

#include <cstdint>
#include <cstring>
#include <optional>
#include <vector>

#include "engine/io/byte_cursor.h"
#include "engine/io/lzf_decompress.h"
#include "engine/io/point_sink.h"
#include "engine/io/text_cursor.h"

namespace symscan {
namespace {

using io_internal::TextCursor;

struct Field {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
  std::size_t offset = 0;  // within a binary record
};

// Decodes the first element of a field stored at `p`.
double Decode(const Field& f, const char* p) {
  using io_internal::LoadLe;
  switch (f.type) {
    case 'F': return f.size == 8 ? LoadLe<double>(p) : static_cast<double>(LoadLe<float>(p));
    case 'I':
      switch (f.size) {
        case 1: return LoadLe<std::int8_t>(p);
        case 2: return LoadLe<std::int16_t>(p);
        case 4: return LoadLe<std::int32_t>(p);
        default: return static_cast<double>(LoadLe<std::int64_t>(p));
      }
    default:
      switch (f.size) {
        case 1: return LoadLe<std::uint8_t>(p);
        case 2: return LoadLe<std::uint16_t>(p);
        case 4: return LoadLe<std::uint32_t>(p);
        default: return static_cast<double>(LoadLe<std::uint64_t>(p));
      }
  }
}

std::uint32_t DecodeRgb(const Field& f, const char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);  // float-packed or uint32: same bits
  (void)f;
  return v;
}

// What the header says: the fields and how many points, in which DATA encoding.
struct PcdHeader {
  std::vector<Field> fields;
  std::uint64_t points = 0;
  std::string data_kind;  // ascii | binary | binary_compressed
  std::optional<Eigen::Vector3d> viewpoint;
  const char* body = nullptr;  // first byte after the DATA line
};

// The field indices the reader uses (-1 when absent) and the binary record size.
struct PcdColumns {
  int x = -1, y = -1, z = -1, nx = -1, ny = -1, nz = -1, intensity = -1, rgb = -1;
  std::size_t record_bytes = 0;
  bool has_normals() const { return nx >= 0 && ny >= 0 && nz >= 0; }
};

// SIZE, TYPE or COUNT: one entry per field.
Status ParseFieldAttribute(std::string_view kw, const std::vector<std::string_view>& args, std::vector<Field>& fields,
                           const std::string& R, const std::string& name) {
  if (args.size() != fields.size()) {
    return InvalidArgumentError(R + ": " + std::string(kw) + " has " + std::to_string(args.size()) +
                                " entries but FIELDS has " + std::to_string(fields.size()) + " in " + name);
  }
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (kw == "TYPE") {
      if (args[i].size() != 1 || (args[i][0] != 'F' && args[i][0] != 'I' && args[i][0] != 'U'))
        return InvalidArgumentError(R + ": bad TYPE '" + std::string(args[i]) + "' in " + name);
      fields[i].type = args[i][0];
    } else {
      int v = 0;
      if (!io_internal::ParseInt(args[i], v) || v <= 0 || v > 1 << 20)
        return InvalidArgumentError(R + ": bad " + std::string(kw) + " '" + std::string(args[i]) + "' in " + name);
      (kw == "SIZE" ? fields[i].size : fields[i].count) = v;
    }
  }
  return Status::Ok();
}

// Reads the header lines up to and including DATA.
StatusOr<PcdHeader> ParsePcdHeader(std::string_view data, const std::string& R, const std::string& name) {
  TextCursor header(data);
  PcdHeader h;
  std::uint64_t width = 0, height = 1;
  bool have_points = false, have_width = false;
  while (!header.at_end()) {
    const std::string_view line = header.Line();
    TextCursor lc(line);
    const std::string_view kw = lc.Token();
    if (kw.empty() || kw.front() == '#') continue;
    std::vector<std::string_view> args;
    for (auto t = lc.Token(); !t.empty(); t = lc.Token()) args.push_back(t);
    if (kw == "VERSION") continue;
    if (kw == "FIELDS" || kw == "COLUMNS") {
      h.fields.clear();
      for (auto a : args) h.fields.push_back(Field{std::string(a)});
    } else if (kw == "SIZE" || kw == "TYPE" || kw == "COUNT") {
      SYMSCAN_RETURN_IF_ERROR(ParseFieldAttribute(kw, args, h.fields, R, name));
    } else if (kw == "WIDTH") {
      if (args.size() != 1 || !io_internal::ParseInt(args[0], width)) return InvalidArgumentError(R + ": bad WIDTH in " + name);
      have_width = true;
    } else if (kw == "HEIGHT") {
      if (args.size() != 1 || !io_internal::ParseInt(args[0], height)) return InvalidArgumentError(R + ": bad HEIGHT in " + name);
    } else if (kw == "POINTS") {
      if (args.size() != 1 || !io_internal::ParseInt(args[0], h.points)) return InvalidArgumentError(R + ": bad POINTS in " + name);
      have_points = true;
    } else if (kw == "VIEWPOINT") {
      double v[7];
      if (args.size() != 7) return InvalidArgumentError(R + ": VIEWPOINT needs 7 numbers in " + name);
      for (int i = 0; i < 7; ++i)
        if (!io_internal::ParseDouble(args[i], v[i])) return InvalidArgumentError(R + ": bad VIEWPOINT in " + name);
      h.viewpoint = Eigen::Vector3d(v[0], v[1], v[2]);
    } else if (kw == "DATA") {
      if (args.size() != 1) return InvalidArgumentError(R + ": bad DATA line in " + name);
      h.data_kind = std::string(args[0]);
      break;
    } else {
      return InvalidArgumentError(R + ": unknown header keyword '" + std::string(kw.substr(0, 40)) + "' in " + name);
    }
  }
  if (h.data_kind.empty()) return DataLossError(R + ": " + name + " has no DATA line (truncated header)");
  if (h.data_kind != "ascii" && h.data_kind != "binary" && h.data_kind != "binary_compressed")
    return InvalidArgumentError(R + ": unsupported DATA '" + h.data_kind + "' in " + name);
  if (!have_points) {
    if (!have_width) return InvalidArgumentError(R + ": " + name + " has neither POINTS nor WIDTH");
    h.points = width * height;
  }
  h.body = header.data();
  return h;
}

// Sets each field's offset in a binary record and finds the fields the reader uses.
StatusOr<PcdColumns> LayOutFields(std::vector<Field>& fields, const std::string& R, const std::string& name) {
  PcdColumns c;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    Field& f = fields[i];
    if ((f.type == 'F' && f.size != 4 && f.size != 8) || (f.size != 1 && f.size != 2 && f.size != 4 && f.size != 8))
      return InvalidArgumentError(R + ": field '" + f.name + "' has unsupported SIZE " + std::to_string(f.size) + " in " + name);
    f.offset = c.record_bytes;
    c.record_bytes += static_cast<std::size_t>(f.size) * f.count;
    const int ii = static_cast<int>(i);
    if (f.name == "x") c.x = ii;
    else if (f.name == "y") c.y = ii;
    else if (f.name == "z") c.z = ii;
    else if (f.name == "normal_x") c.nx = ii;
    else if (f.name == "normal_y") c.ny = ii;
    else if (f.name == "normal_z") c.nz = ii;
    else if (f.name == "intensity") c.intensity = ii;
    else if ((f.name == "rgb" || f.name == "rgba") && f.size == 4) c.rgb = ii;
  }
  if (c.x < 0 || c.y < 0 || c.z < 0) return InvalidArgumentError(R + ": " + name + " has no x, y and z fields");
  return c;
}

// binary_compressed: two uint32 sizes, then one LZF block holding the fields column by column.
StatusOr<std::vector<char>> DecompressBody(const PcdHeader& h, const PcdColumns& c, const char* end, const ReadOptions& options,
                                           const std::string& R, const std::string& name) {
  io_internal::ByteCursor cursor(h.body, end);
  std::uint32_t csize = 0, usize = 0;
  if (!cursor.Read(csize) || !cursor.Read(usize)) return DataLossError(R + ": " + name + " ends before the compressed-size words");
  if (csize > cursor.remaining()) {
    return DataLossError(R + ": " + name + " says " + std::to_string(csize) + " compressed bytes but " +
                         std::to_string(cursor.remaining()) + " remain (truncated)");
  }
  SYMSCAN_RETURN_IF_ERROR(io_internal::CheckDeclaredCount(R, name, "points", h.points, options.max_points, UINT64_MAX, 1));
  if (static_cast<std::uint64_t>(usize) != h.points * c.record_bytes) {
    return DataLossError(R + ": uncompressed size " + std::to_string(usize) + " != POINTS x record size (" +
                         std::to_string(h.points * c.record_bytes) + ") in " + name);
  }
  return LzfDecompress(std::string_view(cursor.data(), csize), usize);
}

// One ascii record: every value parsed, the first of each field kept (rgb as its bits).
Status ParseAsciiRecord(TextCursor& text, const std::vector<Field>& fields, const PcdColumns& c, std::uint64_t r,
                        std::uint64_t points, std::vector<double>& vals, std::uint32_t& rgb, const std::string& R,
                        const std::string& name) {
  for (std::size_t i = 0; i < fields.size(); ++i) {
    for (int k = 0; k < fields[i].count; ++k) {
      double v = 0;
      if (!io_internal::ParseDouble(text.Token(), v)) {
        return DataLossError(R + ": " + name + " has a missing or malformed value in point " + std::to_string(r) + " of " +
                             std::to_string(points));
      }
      if (k != 0) continue;
      vals[i] = v;
      if (static_cast<int>(i) == c.rgb) {
        const float fv = static_cast<float>(v);
        if (fields[i].type == 'F') std::memcpy(&rgb, &fv, 4);
        else rgb = static_cast<std::uint32_t>(v);
      }
    }
  }
  return Status::Ok();
}

// Decodes every record (ascii text, or binary rows / columns at `records`) into the sink.
Status ReadPcdRecords(const PcdHeader& h, const PcdColumns& c, const char* records, bool column_major, const char* end,
                      io_internal::PointSink& sink, const std::string& R, const std::string& name) {
  const std::vector<Field>& fields = h.fields;
  std::vector<double> vals(fields.size());
  std::uint32_t rgb = 0;
  TextCursor text(h.body, end);
  const bool has_n = c.has_normals();
  for (std::uint64_t r = 0; r < h.points; ++r) {
    if (h.data_kind == "ascii") {
      SYMSCAN_RETURN_IF_ERROR(ParseAsciiRecord(text, fields, c, r, h.points, vals, rgb, R, name));
    } else {
      for (std::size_t i = 0; i < fields.size(); ++i) {
        const Field& f = fields[i];
        const char* p = column_major ? records + f.offset * h.points + r * static_cast<std::size_t>(f.size) * f.count
                                     : records + r * c.record_bytes + f.offset;
        vals[i] = Decode(f, p);
        if (static_cast<int>(i) == c.rgb) rgb = DecodeRgb(f, p);
      }
    }
    const Eigen::Vector3d xyz(vals[c.x], vals[c.y], vals[c.z]);
    Eigen::Vector3d n;
    if (has_n) n = Eigen::Vector3d(vals[c.nx], vals[c.ny], vals[c.nz]);
    float inten = c.intensity >= 0 ? static_cast<float>(vals[c.intensity]) : 0.0f;
    std::array<std::uint8_t, 3> col{};
    if (c.rgb >= 0) {
      col = {static_cast<std::uint8_t>((rgb >> 16) & 0xff), static_cast<std::uint8_t>((rgb >> 8) & 0xff),
             static_cast<std::uint8_t>(rgb & 0xff)};
    }
    if (!sink.Add(r, xyz, has_n ? &n : nullptr, c.intensity >= 0 ? &inten : nullptr, c.rgb >= 0 ? &col : nullptr))
      return sink.status();
  }
  return Status::Ok();
}

}  // namespace

StatusOr<ScanData> ReadPcd(std::string_view data, const std::string& name, const ReadOptions& options) {
  const std::string R = "ReadPcd";
  SYMSCAN_ASSIGN_OR_RETURN(PcdHeader h, ParsePcdHeader(data, R, name));
  SYMSCAN_ASSIGN_OR_RETURN(const PcdColumns c, LayOutFields(h.fields, R, name));
  const char* end = data.data() + data.size();

  std::vector<char> decompressed;
  const char* records = h.body;
  const bool column_major = h.data_kind == "binary_compressed";
  if (column_major) {
    SYMSCAN_ASSIGN_OR_RETURN(decompressed, DecompressBody(h, c, end, options, R, name));
    records = decompressed.data();
  } else {
    const std::uint64_t body_bytes = static_cast<std::uint64_t>(end - h.body);
    SYMSCAN_RETURN_IF_ERROR(io_internal::CheckDeclaredCount(R, name, "points", h.points, options.max_points, body_bytes,
                                                            h.data_kind == "binary" ? c.record_bytes : h.fields.size() * 2));
  }
  io_internal::PointSink sink(options, R, name);
  sink.Reserve(h.points, c.has_normals(), c.intensity >= 0, c.rgb >= 0);
  SYMSCAN_RETURN_IF_ERROR(ReadPcdRecords(h, c, records, column_major, end, sink, R, name));

  ScanData out;
  out.format = "pcd/" + h.data_kind;
  out.declared_points = h.points;
  out.dropped_non_finite = sink.dropped();
  out.source_index = sink.TakeSourceIndex();
  out.cloud = sink.TakeCloud();
  if (h.viewpoint) out.cloud.scanner_position = *h.viewpoint - out.cloud.origin;
  return out;
}

}  // namespace symscan
