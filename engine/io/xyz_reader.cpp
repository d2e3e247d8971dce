#include "engine/io/xyz_reader.h"

#include <algorithm>
#include <array>

#include "engine/io/point_sink.h"
#include "engine/io/text_cursor.h"

namespace symscan {

StatusOr<ScanData> ReadXyz(std::string_view data, const std::string& name, bool pts_layout,
                           const ReadOptions& options) {
  const std::string R = "ReadXyz";
  io_internal::TextCursor text(data);
  io_internal::PointSink sink(options, R, name);
  ScanData out;
  out.format = pts_layout ? "pts" : "xyz";
  int columns = -1;
  std::size_t record = 0;
  bool first_line = true;
  std::array<double, 16> v{};
  std::string line_buf;
  while (!text.at_end()) {
    const std::size_t line_no = text.line();
    std::string_view line = text.Line();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos) continue;
    line.remove_prefix(first);
    if (line.front() == '#' || line.substr(0, 2) == "//") continue;
    if (line.find(',') != std::string_view::npos) {
      line_buf.assign(line);
      std::replace(line_buf.begin(), line_buf.end(), ',', ' ');
      line = line_buf;
    }
    io_internal::TextCursor lc(line);
    int n = 0;
    bool ok = true;
    for (auto t = lc.Token(); !t.empty(); t = lc.Token()) {
      if (n >= static_cast<int>(v.size()) || !io_internal::ParseDouble(t, v[n])) {
        ok = false;
        break;
      }
      ++n;
    }
    if (first_line) {
      first_line = false;
      std::uint64_t count = 0;
      if (n == 1 && ok && io_internal::ParseInt(line.substr(0, line.find_first_of(" \t")), count)) {
        SYMSCAN_RETURN_IF_ERROR(io_internal::CheckDeclaredCount(R, name, "points", count, options.max_points,
                                                                data.size(), 6));
        out.declared_points = count;
        sink.Reserve(count, false, false, false);
        continue;
      }
    }
    if (!ok || n < 3) {
      return InvalidArgumentError(R + ": line " + std::to_string(line_no) + " of " + name +
                                  " is not a row of at least 3 numbers: '" + std::string(line.substr(0, 60)) + "'");
    }
    if (columns < 0) {
      columns = n;  // extra columns beyond the documented layouts are ignored
    } else if (n != columns) {
      return InvalidArgumentError(R + ": line " + std::to_string(line_no) + " of " + name + " has " + std::to_string(n) +
                                  " columns, earlier lines have " + std::to_string(columns));
    }
    if (record >= options.max_points) {
      return ResourceExhaustedError(R + ": " + name + " has more than max_points = " + std::to_string(options.max_points) + " points");
    }
    const Eigen::Vector3d xyz(v[0], v[1], v[2]);
    Eigen::Vector3d nrm;
    float inten = 0;
    std::array<std::uint8_t, 3> col{};
    auto to8 = [](double c) { return static_cast<std::uint8_t>(std::clamp(c, 0.0, 255.0)); };
    const bool has_i = columns == 4 || columns == 5 || columns >= 7;
    const bool has_n = columns == 6 && !pts_layout;
    const bool has_c = (columns == 6 && pts_layout) || columns >= 7;
    if (has_i) inten = static_cast<float>(v[3]);
    if (has_n) nrm = Eigen::Vector3d(v[3], v[4], v[5]);
    if (has_c) {
      const int o = columns >= 7 ? 4 : 3;
      col = {to8(v[o]), to8(v[o + 1]), to8(v[o + 2])};
    }
    if (!sink.Add(record, xyz, has_n ? &nrm : nullptr, has_i ? &inten : nullptr, has_c ? &col : nullptr)) return sink.status();
    ++record;
  }
  if (out.declared_points == 0) out.declared_points = record;
  out.dropped_non_finite = sink.dropped();
  out.source_index = sink.TakeSourceIndex();
  out.cloud = sink.TakeCloud();
  return out;
}

}  // namespace symscan
