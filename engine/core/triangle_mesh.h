// TriangleMesh: indexed triangles, vertices relative to a double `origin` (see PointCloud).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace symscan {

struct TriangleMesh {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3f> vertices;
  // Vertex indices, counter-clockwise seen from the outside.
  std::vector<std::array<std::uint32_t, 3>> faces;

  bool empty() const { return faces.empty(); }
  // Unnormalised face normal (length = 2 * area).
  Eigen::Vector3f FaceNormalScaled(std::size_t f) const {
    const auto& t = faces[f];
    return (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
  }
};

}  // namespace symscan
