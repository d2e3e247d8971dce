// WriteMeshPly: a triangle mesh and/or a set of line segments as binary little-endian PLY
// (vertex, face and edge elements), laid out so MeshLab and CloudCompare open them: vertices as
// absolute double x y z (origin + position), faces as `vertex_indices` lists with optional int
// properties per face (MeshLab shows them as face quality / CloudCompare as scalar fields), and
// segments as `edge` elements (vertex1, vertex2) with optional int properties.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"

namespace symscan {

struct MeshPlyIntProperty {
  std::string name;
  std::vector<std::int32_t> values;  // one per face (or per segment)
};

struct MeshPlyContent {
  const TriangleMesh* mesh = nullptr;                    // may be null: segments only
  std::vector<MeshPlyIntProperty> face_properties = {};  // one value per face of `mesh`
  // Segments in the mesh's relative frame (absolute = origin + point); `origin` when there is
  // no mesh.
  std::vector<std::array<Eigen::Vector3d, 2>> segments = {};
  std::vector<MeshPlyIntProperty> segment_properties = {};
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<std::string> comments = {};
};

// INVALID_ARGUMENT when a property's length differs from its element count or a face refers
// to a missing vertex; INTERNAL on an I/O error. Written atomically.
Status WriteMeshPly(const std::string& path, const MeshPlyContent& content);

}  // namespace symscan
