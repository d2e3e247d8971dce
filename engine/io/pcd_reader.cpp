#include "engine/io/pcd_reader.h"

#include <cstdint>
#include <cstring>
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

}  // namespace

StatusOr<ScanData> ReadPcd(std::string_view data, const std::string& name, const ReadOptions& options) {
  const std::string R = "ReadPcd";
  TextCursor header(data);
  std::vector<Field> fields;
  std::uint64_t width = 0, height = 1, points = 0;
  bool have_points = false, have_width = false;
  std::string data_kind;
  std::optional<Eigen::Vector3d> viewpoint;
  while (!header.at_end()) {
    const std::string_view line = header.Line();
    TextCursor lc(line);
    const std::string_view kw = lc.Token();
    if (kw.empty() || kw.front() == '#') continue;
    std::vector<std::string_view> args;
    for (auto t = lc.Token(); !t.empty(); t = lc.Token()) args.push_back(t);
    if (kw == "VERSION") continue;
    if (kw == "FIELDS" || kw == "COLUMNS") {
      fields.clear();
      for (auto a : args) fields.push_back(Field{std::string(a)});
    } else if (kw == "SIZE" || kw == "TYPE" || kw == "COUNT") {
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
    } else if (kw == "WIDTH") {
      if (args.size() != 1 || !io_internal::ParseInt(args[0], width)) return InvalidArgumentError(R + ": bad WIDTH in " + name);
      have_width = true;
    } else if (kw == "HEIGHT") {
      if (args.size() != 1 || !io_internal::ParseInt(args[0], height)) return InvalidArgumentError(R + ": bad HEIGHT in " + name);
    } else if (kw == "POINTS") {
      if (args.size() != 1 || !io_internal::ParseInt(args[0], points)) return InvalidArgumentError(R + ": bad POINTS in " + name);
      have_points = true;
    } else if (kw == "VIEWPOINT") {
      double v[7];
      if (args.size() != 7) return InvalidArgumentError(R + ": VIEWPOINT needs 7 numbers in " + name);
      for (int i = 0; i < 7; ++i)
        if (!io_internal::ParseDouble(args[i], v[i])) return InvalidArgumentError(R + ": bad VIEWPOINT in " + name);
      viewpoint = Eigen::Vector3d(v[0], v[1], v[2]);
    } else if (kw == "DATA") {
      if (args.size() != 1) return InvalidArgumentError(R + ": bad DATA line in " + name);
      data_kind = std::string(args[0]);
      break;
    } else {
      return InvalidArgumentError(R + ": unknown header keyword '" + std::string(kw.substr(0, 40)) + "' in " + name);
    }
  }
  if (data_kind.empty()) return DataLossError(R + ": " + name + " has no DATA line (truncated header)");
  if (data_kind != "ascii" && data_kind != "binary" && data_kind != "binary_compressed")
    return InvalidArgumentError(R + ": unsupported DATA '" + data_kind + "' in " + name);
  if (!have_points) {
    if (!have_width) return InvalidArgumentError(R + ": " + name + " has neither POINTS nor WIDTH");
    points = width * height;
  }
  int fx = -1, fy = -1, fz = -1, fnx = -1, fny = -1, fnz = -1, fi = -1, fc = -1;
  std::size_t record = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    Field& f = fields[i];
    if ((f.type == 'F' && f.size != 4 && f.size != 8) || (f.size != 1 && f.size != 2 && f.size != 4 && f.size != 8))
      return InvalidArgumentError(R + ": field '" + f.name + "' has unsupported SIZE " + std::to_string(f.size) + " in " + name);
    f.offset = record;
    record += static_cast<std::size_t>(f.size) * f.count;
    const int ii = static_cast<int>(i);
    if (f.name == "x") fx = ii;
    else if (f.name == "y") fy = ii;
    else if (f.name == "z") fz = ii;
    else if (f.name == "normal_x") fnx = ii;
    else if (f.name == "normal_y") fny = ii;
    else if (f.name == "normal_z") fnz = ii;
    else if (f.name == "intensity") fi = ii;
    else if ((f.name == "rgb" || f.name == "rgba") && f.size == 4) fc = ii;
  }
  if (fx < 0 || fy < 0 || fz < 0) return InvalidArgumentError(R + ": " + name + " has no x, y and z fields");
  const bool has_n = fnx >= 0 && fny >= 0 && fnz >= 0;
  const char* body = header.data();
  const char* end = data.data() + data.size();
  const std::uint64_t body_bytes = static_cast<std::uint64_t>(end - body);

  ScanData out;
  out.format = "pcd/" + data_kind;
  out.declared_points = points;
  io_internal::PointSink sink(options, R, name);

  std::vector<char> decompressed;
  const char* records = body;
  bool column_major = false;
  if (data_kind == "binary_compressed") {
    io_internal::ByteCursor c(body, end);
    std::uint32_t csize = 0, usize = 0;
    if (!c.Read(csize) || !c.Read(usize)) return DataLossError(R + ": " + name + " ends before the compressed-size words");
    if (csize > c.remaining()) {
      return DataLossError(R + ": " + name + " says " + std::to_string(csize) + " compressed bytes but " +
                           std::to_string(c.remaining()) + " remain (truncated)");
    }
    SYMSCAN_RETURN_IF_ERROR(io_internal::CheckDeclaredCount(R, name, "points", points, options.max_points, UINT64_MAX, 1));
    if (static_cast<std::uint64_t>(usize) != points * record) {
      return DataLossError(R + ": uncompressed size " + std::to_string(usize) + " != POINTS x record size (" +
                           std::to_string(points * record) + ") in " + name);
    }
    SYMSCAN_ASSIGN_OR_RETURN(decompressed, LzfDecompress(std::string_view(c.data(), csize), usize));
    records = decompressed.data();
    column_major = true;
  } else {
    SYMSCAN_RETURN_IF_ERROR(io_internal::CheckDeclaredCount(R, name, "points", points, options.max_points, body_bytes,
                                                            data_kind == "binary" ? record : fields.size() * 2));
  }
  sink.Reserve(points, has_n, fi >= 0, fc >= 0);

  std::vector<double> vals(fields.size());
  std::vector<std::uint32_t> rgb(fields.size());
  TextCursor text(body, end);
  for (std::uint64_t r = 0; r < points; ++r) {
    if (data_kind == "ascii") {
      for (std::size_t i = 0; i < fields.size(); ++i) {
        for (int k = 0; k < fields[i].count; ++k) {
          double v = 0;
          if (!io_internal::ParseDouble(text.Token(), v)) {
            return DataLossError(R + ": " + name + " has a missing or malformed value in point " + std::to_string(r) +
                                 " of " + std::to_string(points));
          }
          if (k == 0) {
            vals[i] = v;
            if (static_cast<int>(i) == fc) {
              float fv = static_cast<float>(v);
              if (fields[i].type == 'F') std::memcpy(&rgb[i], &fv, 4);
              else rgb[i] = static_cast<std::uint32_t>(v);
            }
          }
        }
      }
    } else {
      for (std::size_t i = 0; i < fields.size(); ++i) {
        const Field& f = fields[i];
        const char* p = column_major ? records + f.offset * points + r * static_cast<std::size_t>(f.size) * f.count
                                     : records + r * record + f.offset;
        vals[i] = Decode(f, p);
        if (static_cast<int>(i) == fc) rgb[i] = DecodeRgb(f, p);
      }
    }
    const Eigen::Vector3d xyz(vals[fx], vals[fy], vals[fz]);
    Eigen::Vector3d n;
    if (has_n) n = Eigen::Vector3d(vals[fnx], vals[fny], vals[fnz]);
    float inten = fi >= 0 ? static_cast<float>(vals[fi]) : 0.0f;
    std::array<std::uint8_t, 3> col{};
    if (fc >= 0) {
      const std::uint32_t c = rgb[fc];
      col = {static_cast<std::uint8_t>((c >> 16) & 0xff), static_cast<std::uint8_t>((c >> 8) & 0xff),
             static_cast<std::uint8_t>(c & 0xff)};
    }
    if (!sink.Add(r, xyz, has_n ? &n : nullptr, fi >= 0 ? &inten : nullptr, fc >= 0 ? &col : nullptr)) return sink.status();
  }
  out.dropped_non_finite = sink.dropped();
  out.source_index = sink.TakeSourceIndex();
  out.cloud = sink.TakeCloud();
  if (viewpoint) out.cloud.scanner_position = *viewpoint - out.cloud.origin;
  return out;
}

}  // namespace symscan
