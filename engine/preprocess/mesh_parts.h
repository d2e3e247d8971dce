// MeshParts: the connected pieces of a triangle mesh, the natural segments of a model that was
// assembled from parts (a wheel, a window, a baluster, each a piece of its own). Vertices at the
// same position, bit for bit, are welded first, so that seams of normals or texture
// coordinates (split vertices) do not split a piece; faces that share a welded vertex belong to
// one piece. Pieces that touch without a vertex at a common position stay apart.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/core/triangle_mesh.h"

namespace symscan {

// Per vertex, the lowest-numbered vertex at the same position (its welded id).
std::vector<std::uint32_t> WeldVertices(const TriangleMesh& mesh);

struct MeshParts {
  std::vector<std::int32_t> face_part;  // per face, its piece: 0..count-1, numbered by first face
  std::size_t count = 0;
};

// Faces whose vertex indices are out of range belong to no piece (-1).
MeshParts FindMeshParts(const TriangleMesh& mesh);

}  // namespace symscan
