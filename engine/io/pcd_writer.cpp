#include "engine/io/pcd_writer.h"

#include "engine/io/atomic_file.h"

#include <cstring>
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
  AtomicFile f(path, "WritePcd");
  SYMSCAN_RETURN_IF_ERROR(f.Open());
  SYMSCAN_RETURN_IF_ERROR(f.Write(h.str()));
  std::string body;
  body.reserve(cloud.size() * static_cast<std::size_t>(fields) * 4);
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
    body.append(rec.data(), rec.size());
  }
  SYMSCAN_RETURN_IF_ERROR(f.Write(body));
  return f.Commit();
}

}  // namespace symscan
