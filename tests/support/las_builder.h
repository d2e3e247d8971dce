// MakeLas: a small uncompressed LAS file built byte by byte for the reader and writer tests.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace symscan::testing {

// Builds an uncompressed LAS file: version 1.minor, given point format and records.
inline std::string MakeLas(int minor, int format, int record_length, const std::vector<Eigen::Vector3i>& xyz,
                    const Eigen::Vector3d& scale, const Eigen::Vector3d& offset, std::uint64_t declared = UINT64_MAX) {
  const int header_size = minor >= 4 ? 375 : 227;
  std::string h(static_cast<std::size_t>(header_size), '\0');
  std::memcpy(h.data(), "LASF", 4);
  h[24] = 1;
  h[25] = static_cast<char>(minor);
  auto put = [&](std::size_t off, auto v) { std::memcpy(h.data() + off, &v, sizeof(v)); };
  put(94, static_cast<std::uint16_t>(header_size));
  put(96, static_cast<std::uint32_t>(header_size));
  h[104] = static_cast<char>(format);
  put(105, static_cast<std::uint16_t>(record_length));
  const std::uint64_t n = declared == UINT64_MAX ? xyz.size() : declared;
  put(107, static_cast<std::uint32_t>(format >= 6 ? 0 : n));
  for (int i = 0; i < 3; ++i) put(131 + 8 * i, scale[i]), put(155 + 8 * i, offset[i]);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const auto& p : xyz) {
    const Eigen::Vector3d a = p.cast<double>().cwiseProduct(scale) + offset;
    lo = lo.cwiseMin(a), hi = hi.cwiseMax(a);
  }
  put(179, hi.x()), put(187, lo.x()), put(195, hi.y()), put(203, lo.y()), put(211, hi.z()), put(219, lo.z());
  if (minor >= 4) put(247, n);
  std::string body;
  for (std::size_t i = 0; i < xyz.size(); ++i) {
    std::string rec(static_cast<std::size_t>(record_length), '\0');
    std::memcpy(rec.data(), xyz[i].data(), 12);
    const std::uint16_t inten = static_cast<std::uint16_t>(100 + i);
    std::memcpy(rec.data() + 12, &inten, 2);
    const int rgb = format == 3 ? 28 : format == 7 ? 30 : format == 2 ? 20 : -1;
    if (rgb >= 0) {
      const std::uint16_t c[3] = {65535, 32768, 256};
      std::memcpy(rec.data() + rgb, c, 6);
    }
    body += rec;
  }
  return h + body;
}

}  // namespace symscan::testing
