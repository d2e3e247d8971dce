// ScanData and ReadOptions: what every reader returns and takes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"

namespace symscan {

// What to do with points whose coordinates (or normals) are NaN or infinite.
enum class NonFinitePolicy {
  kDrop,    // drop the point and count it in ScanData::dropped_non_finite
  kReject,  // fail the read with INVALID_ARGUMENT naming the first bad record
};

struct ReadOptions {
  NonFinitePolicy non_finite = NonFinitePolicy::kDrop;
  // Upper bound on the number of points (or vertices) a file may declare; larger files are
  // refused with RESOURCE_EXHAUSTED before any allocation. Range: >= 1.
  std::size_t max_points = 1'000'000'000;
  // Upper bound on the number of faces a mesh may declare.
  std::size_t max_faces = 1'000'000'000;
  // Absolute coordinates of the local frame's origin. When unset, the reader picks one:
  // the first finite point (or the LAS bounds centre) rounded to whole units if any of its
  // coordinates has magnitude >= `auto_origin_threshold`, else (0,0,0).
  std::optional<Eigen::Vector3d> origin;
  double auto_origin_threshold = 1.0e4;
  // PLY only: also return the other scalar vertex properties (labels, curvature, ...).
  bool keep_extra_properties = false;
};

struct ScanData {
  PointCloud cloud;  // for meshes: the vertices (with their normals when the file has them)
  std::optional<TriangleMesh> mesh;
  // Format tag, e.g. "ply/binary_little_endian", "pcd/binary_compressed", "las/1.4/fmt6".
  std::string format;
  std::size_t declared_points = 0;
  std::size_t dropped_non_finite = 0;
  // Per point of `cloud`, its 0-based record index in the file; empty when no record was
  // dropped (then point i is record i).
  std::vector<std::uint64_t> source_index;
  // With ReadOptions::keep_extra_properties: name -> one value per kept point.
  std::vector<std::pair<std::string, std::vector<float>>> extra_properties;
};

}  // namespace symscan
