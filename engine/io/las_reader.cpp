#include "engine/io/las_reader.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>

#include "engine/io/byte_cursor.h"
#include "engine/io/point_sink.h"

namespace symscan {
namespace {

constexpr std::array<int, 11> kRecordSize = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
constexpr std::array<int, 11> kRgbOffset = {-1, -1, 20, 28, -1, 28, -1, 30, 30, -1, 30};

std::string FixedString(const char* p, std::size_t n) {
  std::string s(p, n);
  s.resize(std::min(s.find('\0'), s.size()));
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// The VLRs (and, for LAS 1.4, the EVLRs) as far as they lie inside the file; the CRS from the
// LASF_Projection records.
void ReadRecords(std::string_view data, std::uint16_t header_size, LasInfo& info) {
  using io_internal::LoadLe;
  const char* h = data.data();
  const auto add = [&](std::uint64_t at, bool extended) -> std::uint64_t {
    const std::uint64_t head = extended ? 60 : 54;
    if (at > data.size() || data.size() - at < head) return 0;  // no overflow for any `at`
    LasVlr v;
    v.user_id = FixedString(h + at + 2, 16);
    v.record_id = LoadLe<std::uint16_t>(h + at + 18);
    v.length = extended ? LoadLe<std::uint64_t>(h + at + 20) : LoadLe<std::uint16_t>(h + at + 20);
    v.description = FixedString(h + at + (extended ? 28 : 22), 32);
    v.extended = extended;
    if (v.length > data.size() - at - head) return 0;
    if (v.user_id == "LASF_Projection") {
      if (v.record_id == 2112) {
        info.crs_kind = "wkt";
        info.crs_wkt = FixedString(h + at + head, static_cast<std::size_t>(std::min<std::uint64_t>(v.length, 1 << 20)));
      } else if (v.record_id == 34735 && info.crs_kind.empty()) {
        info.crs_kind = "geotiff";
      }
    }
    info.vlrs.push_back(std::move(v));
    return head + info.vlrs.back().length;
  };
  const std::uint32_t vlrs = LoadLe<std::uint32_t>(h + 100);
  std::uint64_t at = header_size;
  for (std::uint32_t k = 0; k < vlrs && k < 65535; ++k) {
    const std::uint64_t size = add(at, false);
    if (size == 0) break;
    at += size;
  }
  if (info.version_minor >= 4 && header_size >= 375) {
    std::uint64_t e = LoadLe<std::uint64_t>(h + 235);
    const std::uint32_t evlrs = LoadLe<std::uint32_t>(h + 243);
    for (std::uint32_t k = 0; k < evlrs && k < 65535 && e > 0; ++k) {
      const std::uint64_t size = add(e, true);
      if (size == 0) break;
      e += size;
    }
  }
}

}  // namespace

StatusOr<ScanData> ReadLas(std::string_view data, const std::string& name, const ReadOptions& options) {
  using io_internal::LoadLe;
  const std::string R = "ReadLas";
  if (data.size() < 227) {
    return DataLossError(R + ": " + name + " is " + std::to_string(data.size()) +
                         " bytes, shorter than the 227-byte LAS header (truncated)");
  }
  if (data.substr(0, 4) != "LASF") return InvalidArgumentError(R + ": " + name + " does not start with 'LASF'");
  const char* h = data.data();
  const int major = static_cast<unsigned char>(h[24]);
  const int minor = static_cast<unsigned char>(h[25]);
  if (major != 1 || minor > 4) {
    return UnimplementedError(R + ": LAS version " + std::to_string(major) + "." + std::to_string(minor) + " of " + name +
                              " is not supported (1.0-1.4 are)");
  }
  const auto header_size = LoadLe<std::uint16_t>(h + 94);
  const auto point_offset = LoadLe<std::uint32_t>(h + 96);
  const auto raw_format = static_cast<unsigned char>(h[104]);
  const auto record_length = LoadLe<std::uint16_t>(h + 105);
  std::uint64_t count = LoadLe<std::uint32_t>(h + 107);
  if (raw_format & 0xC0) {
    return UnimplementedError(R + ": " + name + " is LAZ-compressed (point format byte " + std::to_string(raw_format) +
                              "); only uncompressed LAS is supported, decompress it with laszip first");
  }
  const int format = raw_format;
  if (format > 10) {
    return UnimplementedError(R + ": unsupported LAS point format " + std::to_string(format) + " in " + name +
                              " (formats 0-10 are supported)");
  }
  if (header_size < 227 || header_size > data.size()) {
    return DataLossError(R + ": header size " + std::to_string(header_size) + " of " + name + " is invalid");
  }
  if (minor >= 4 && header_size >= 375) {
    const auto count64 = LoadLe<std::uint64_t>(h + 247);
    if (count == 0 || count64 > count) count = count64;
  }
  if (record_length < kRecordSize[format]) {
    return InvalidArgumentError(R + ": point record length " + std::to_string(record_length) + " < " +
                                std::to_string(kRecordSize[format]) + " required by format " + std::to_string(format) +
                                " in " + name);
  }
  if (point_offset < header_size || point_offset > data.size()) {
    return DataLossError(R + ": offset to point data " + std::to_string(point_offset) + " lies outside " + name +
                         " (" + std::to_string(data.size()) + " bytes)");
  }
  SYMSCAN_RETURN_IF_ERROR(io_internal::CheckDeclaredCount(R, name, "points", count, options.max_points,
                                                          data.size() - point_offset, record_length));
  const Eigen::Vector3d scale(LoadLe<double>(h + 131), LoadLe<double>(h + 139), LoadLe<double>(h + 147));
  const Eigen::Vector3d offset(LoadLe<double>(h + 155), LoadLe<double>(h + 163), LoadLe<double>(h + 171));
  if (!scale.allFinite() || !offset.allFinite() || scale.cwiseAbs().minCoeff() == 0.0) {
    return InvalidArgumentError(R + ": scale or offset in the header of " + name + " is zero or non-finite");
  }
  const Eigen::Vector3d bmax(LoadLe<double>(h + 179), LoadLe<double>(h + 195), LoadLe<double>(h + 211));
  const Eigen::Vector3d bmin(LoadLe<double>(h + 187), LoadLe<double>(h + 203), LoadLe<double>(h + 219));

  ScanData out;
  out.format = "las/" + std::to_string(major) + "." + std::to_string(minor) + "/fmt" + std::to_string(format);
  out.declared_points = count;
  LasInfo& info = out.las.emplace();
  info.version_major = major;
  info.version_minor = minor;
  info.point_format = format;
  info.record_length = record_length;
  info.scale = scale;
  info.offset = offset;
  info.header_min = bmin;
  info.header_max = bmax;
  info.system_identifier = FixedString(h + 26, 32);
  info.generating_software = FixedString(h + 58, 32);
  info.creation_day = LoadLe<std::uint16_t>(h + 90);
  info.creation_year = LoadLe<std::uint16_t>(h + 92);
  info.wkt_crs_flag = (LoadLe<std::uint16_t>(h + 6) & 0x10) != 0;
  ReadRecords(data, header_size, info);
  const bool extended_format = format >= 6;
  info.classification_counts.assign(extended_format ? 256 : 32, 0);
  info.return_counts.assign(extended_format ? 16 : 8, 0);
  io_internal::PointSink sink(options, R, name);
  if (bmax.allFinite() && bmin.allFinite() && (bmax.array() >= bmin.array()).all()) sink.SuggestOrigin(0.5 * (bmin + bmax));
  const int rgb_off = kRgbOffset[format];
  sink.Reserve(count, false, true, rgb_off >= 0);
  out.classification.reserve(count);
  // 16-bit colours are scaled down unless every value fits in 8 bits (some writers store 0-255).
  bool colors_16bit = false;
  if (rgb_off >= 0) {
    for (std::uint64_t i = 0; i < count && !colors_16bit; ++i) {
      const char* p = h + point_offset + i * record_length + rgb_off;
      colors_16bit = LoadLe<std::uint16_t>(p) > 255 || LoadLe<std::uint16_t>(p + 2) > 255 || LoadLe<std::uint16_t>(p + 4) > 255;
    }
  }
  for (std::uint64_t i = 0; i < count; ++i) {
    const char* p = h + point_offset + i * record_length;
    const Eigen::Vector3d xyz(LoadLe<std::int32_t>(p) * scale.x() + offset.x(),
                              LoadLe<std::int32_t>(p + 4) * scale.y() + offset.y(),
                              LoadLe<std::int32_t>(p + 8) * scale.z() + offset.z());
    const float inten = LoadLe<std::uint16_t>(p + 12);
    const auto returns = static_cast<unsigned char>(p[14]);
    ++info.return_counts[extended_format ? (returns & 0x0F) : (returns & 0x07)];
    const auto cls = static_cast<std::uint8_t>(extended_format ? static_cast<unsigned char>(p[16]) : (static_cast<unsigned char>(p[15]) & 0x1F));
    ++info.classification_counts[cls];
    std::array<std::uint8_t, 3> col{};
    if (rgb_off >= 0) {
      const int shift = colors_16bit ? 8 : 0;
      for (int c = 0; c < 3; ++c) col[c] = static_cast<std::uint8_t>(LoadLe<std::uint16_t>(p + rgb_off + 2 * c) >> shift);
    }
    const std::size_t before = sink.kept();
    if (!sink.Add(i, xyz, nullptr, &inten, rgb_off >= 0 ? &col : nullptr)) return sink.status();
    if (sink.kept() > before) out.classification.push_back(cls);
  }
  out.dropped_non_finite = sink.dropped();
  out.source_index = sink.TakeSourceIndex();
  out.cloud = sink.TakeCloud();
  return out;
}

std::vector<std::string> LasPointFields(int f) {
  if (f < 0 || f > 10) return {};
  std::vector<std::string> out = {"x", "y", "z", "intensity"};
  if (f <= 5) {
    out.insert(out.end(), {"return_number", "number_of_returns", "scan_direction", "edge_of_flight_line", "classification",
                           "scan_angle_rank", "user_data", "point_source_id"});
    if (f == 1 || f == 3 || f == 4 || f == 5) out.push_back("gps_time");
    if (f == 2 || f == 3 || f == 5) out.insert(out.end(), {"red", "green", "blue"});
    if (f == 4 || f == 5) out.insert(out.end(), {"wave_packet", "waveform_offset", "waveform_size", "return_point_location", "x_t", "y_t", "z_t"});
    return out;
  }
  out.insert(out.end(), {"return_number", "number_of_returns", "classification_flags", "scanner_channel", "scan_direction",
                         "edge_of_flight_line", "classification", "user_data", "scan_angle", "point_source_id", "gps_time"});
  if (f == 7 || f == 8 || f == 10) out.insert(out.end(), {"red", "green", "blue"});
  if (f == 8 || f == 10) out.push_back("nir");
  if (f == 9 || f == 10) out.insert(out.end(), {"wave_packet", "waveform_offset", "waveform_size", "return_point_location", "x_t", "y_t", "z_t"});
  return out;
}

}  // namespace symscan
