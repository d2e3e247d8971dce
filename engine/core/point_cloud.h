// PointCloud: the engine's scan representation.
//
// Positions are float32 *relative to* a double-precision `origin`, so georeferenced
// coordinates (UTM, 500000.013) keep millimetre precision: absolute = origin + position.
// Every result the engine writes is expressed in the same relative frame and carries the
// origin with it. Optional attributes are either empty or exactly one entry per point.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace symscan {

struct PointCloud {
  // Absolute coordinates of the local frame's zero (input units, usually metres).
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  // Point positions relative to `origin`.
  std::vector<Eigen::Vector3f> positions;
  // Unit surface normals, or empty.
  std::vector<Eigen::Vector3f> normals;
  // Per-point return intensity (file units), or empty.
  std::vector<float> intensity;
  // Per-point 8-bit RGB, or empty.
  std::vector<std::array<std::uint8_t, 3>> colors;
  // Scanner position relative to `origin`, when the file states it.
  std::optional<Eigen::Vector3d> scanner_position;

  std::size_t size() const { return positions.size(); }
  bool empty() const { return positions.empty(); }
  bool has_normals() const { return !normals.empty() && normals.size() == positions.size(); }
  bool has_intensity() const { return !intensity.empty() && intensity.size() == positions.size(); }
  bool has_colors() const { return !colors.empty() && colors.size() == positions.size(); }
};

// Axis-aligned bounds of `positions` (relative frame). Empty clouds give min > max.
struct Bounds {
  Eigen::Vector3f min = Eigen::Vector3f::Constant(1e30f);
  Eigen::Vector3f max = Eigen::Vector3f::Constant(-1e30f);
  Eigen::Vector3f extent() const { return (max - min).cwiseMax(0.0f); }
  float diagonal() const { return extent().norm(); }
};
Bounds ComputeBounds(const std::vector<Eigen::Vector3f>& positions);

}  // namespace symscan
