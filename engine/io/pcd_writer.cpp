#include "engine/io/pcd_writer.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace symscan {

Status WritePcd(const std::string& path, const PointCloud& cloud) {
  const bool n = cloud.has_normals(), in = cloud.has_intensity(), c = cloud.has_colors();
  std::ostringstream h;
  h.precision(17);
  h << "# .PCD v0.7 - written by symscan; origin " << cloud.origin.x() << " " << cloud.origin.y() << " "
    << cloud.origin.z() << "\nVERSION 0.7\nFIELDS x y z" << (n ? " normal_x normal_y normal_z" : "")
    << (in ? " intensity" : "") << (c ? " rgb" : "") << "\n";
  const int fields = 3 + (n ? 3 : 0) + (in ? 1 : 0) + (c ? 1 : 0);
  h << "SIZE";
  for (int i = 0; i < fields; ++i) h << " 4";
  h << "\nTYPE";
  for (int i = 0; i < fields; ++i) h << ((c && i == fields - 1) ? " U" : " F");
  h << "\nCOUNT";
  for (int i = 0; i < fields; ++i) h << " 1";
  const Eigen::Vector3d vp = cloud.scanner_position.value_or(Eigen::Vector3d::Zero());
  h << "\nWIDTH " << cloud.size() << "\nHEIGHT 1\nVIEWPOINT " << vp.x() << " " << vp.y() << " " << vp.z()
    << " 1 0 0 0\nPOINTS " << cloud.size() << "\nDATA binary\n";
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return InternalError("WritePcd: cannot create " + tmp);
    const std::string hs = h.str();
    f.write(hs.data(), static_cast<std::streamsize>(hs.size()));
    std::vector<char> rec(static_cast<std::size_t>(fields) * 4);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      char* o = rec.data();
      std::memcpy(o, cloud.positions[i].data(), 12), o += 12;
      if (n) std::memcpy(o, cloud.normals[i].data(), 12), o += 12;
      if (in) std::memcpy(o, &cloud.intensity[i], 4), o += 4;
      if (c) {
        const std::uint32_t rgb = (std::uint32_t{cloud.colors[i][0]} << 16) | (std::uint32_t{cloud.colors[i][1]} << 8) | cloud.colors[i][2];
        std::memcpy(o, &rgb, 4);
      }
      f.write(rec.data(), static_cast<std::streamsize>(rec.size()));
    }
    f.flush();
    if (!f) return InternalError("WritePcd: write failed for " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return InternalError("WritePcd: cannot rename " + tmp + " to " + path + ": " + ec.message());
  return Status::Ok();
}

}  // namespace symscan
