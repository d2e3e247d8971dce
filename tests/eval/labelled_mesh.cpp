#include "tests/eval/labelled_mesh.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace symscan::eval {

int LabelledMesh::AddType(const std::string& name) {
  type_names.push_back(name);
  return static_cast<int>(type_names.size()) - 1;
}

int LabelledMesh::AddElement(int type, const RigidTransform& placement) {
  elements.push_back({type, placement});
  return static_cast<int>(elements.size()) - 1;
}

void LabelledMesh::AddTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                               const RigidTransform& to_scene, int element) {
  const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.push_back(to_scene.Apply(a).cast<float>());
  mesh.vertices.push_back(to_scene.Apply(b).cast<float>());
  mesh.vertices.push_back(to_scene.Apply(c).cast<float>());
  if (to_scene.is_reflection()) {
    mesh.faces.push_back({base, base + 2, base + 1});
  } else {
    mesh.faces.push_back({base, base + 1, base + 2});
  }
  face_element.push_back(element);
}

void LabelledMesh::AddQuad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                           const Eigen::Vector3d& d, const RigidTransform& to_scene, int element) {
  AddTriangle(a, b, c, to_scene, element);
  AddTriangle(a, c, d, to_scene, element);
}

void LabelledMesh::AddBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const RigidTransform& to_scene,
                          int element) {
  const auto p = [&](int x, int y, int z) {
    return Eigen::Vector3d(x ? hi.x() : lo.x(), y ? hi.y() : lo.y(), z ? hi.z() : lo.z());
  };
  AddQuad(p(0, 0, 1), p(1, 0, 1), p(1, 1, 1), p(0, 1, 1), to_scene, element);  // +z
  AddQuad(p(0, 0, 0), p(0, 1, 0), p(1, 1, 0), p(1, 0, 0), to_scene, element);  // -z
  AddQuad(p(1, 0, 0), p(1, 1, 0), p(1, 1, 1), p(1, 0, 1), to_scene, element);  // +x
  AddQuad(p(0, 0, 0), p(0, 0, 1), p(0, 1, 1), p(0, 1, 0), to_scene, element);  // -x
  AddQuad(p(0, 1, 0), p(0, 1, 1), p(1, 1, 1), p(1, 1, 0), to_scene, element);  // +y
  AddQuad(p(0, 0, 0), p(1, 0, 0), p(1, 0, 1), p(0, 0, 1), to_scene, element);  // -y
}

void LabelledMesh::AddConvexPrism(const std::vector<Eigen::Vector2d>& polygon, double z0, double z1,
                                  const RigidTransform& to_scene, int element, bool open_bottom) {
  const std::size_t n = polygon.size();
  const auto at = [&](std::size_t i, double z) { return Eigen::Vector3d(polygon[i % n].x(), polygon[i % n].y(), z); };
  for (std::size_t i = 1; i + 1 < n; ++i) {
    AddTriangle(at(0, z1), at(i, z1), at(i + 1, z1), to_scene, element);
    if (!open_bottom) AddTriangle(at(0, z0), at(i + 1, z0), at(i, z0), to_scene, element);
  }
  for (std::size_t i = 0; i < n; ++i) AddQuad(at(i, z0), at(i + 1, z0), at(i + 1, z1), at(i, z1), to_scene, element);
}

void LabelledMesh::AddCylinder(double r, double z0, double z1, int segments, const RigidTransform& to_scene,
                               int element) {
  std::vector<Eigen::Vector2d> polygon;
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * std::numbers::pi * i / segments;
    polygon.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  AddConvexPrism(polygon, z0, z1, to_scene, element);
}

void LabelledMesh::AddPixelGlyph(const std::vector<std::string>& rows, double cell, double height,
                                 const RigidTransform& to_scene, int element) {
  const auto filled = [&](int col, int row) {
    return row >= 0 && row < static_cast<int>(rows.size()) && col >= 0 &&
           col < static_cast<int>(rows[static_cast<std::size_t>(row)].size()) &&
           rows[static_cast<std::size_t>(row)][static_cast<std::size_t>(col)] == '#';
  };
  for (int row = 0; row < static_cast<int>(rows.size()); ++row) {
    for (int col = 0; col < static_cast<int>(rows[static_cast<std::size_t>(row)].size()); ++col) {
      if (!filled(col, row)) continue;
      const double x0 = col * cell, x1 = (col + 1) * cell, y1 = -row * cell, y0 = -(row + 1) * cell;
      AddQuad({x0, y0, height}, {x1, y0, height}, {x1, y1, height}, {x0, y1, height}, to_scene, element);
      if (!filled(col + 1, row)) AddQuad({x1, y0, 0}, {x1, y1, 0}, {x1, y1, height}, {x1, y0, height}, to_scene, element);
      if (!filled(col - 1, row)) AddQuad({x0, y1, 0}, {x0, y0, 0}, {x0, y0, height}, {x0, y1, height}, to_scene, element);
      if (!filled(col, row - 1)) AddQuad({x1, y1, 0}, {x0, y1, 0}, {x0, y1, height}, {x1, y1, height}, to_scene, element);
      if (!filled(col, row + 1)) AddQuad({x0, y0, 0}, {x1, y0, 0}, {x1, y0, height}, {x0, y0, height}, to_scene, element);
    }
  }
}

void LabelledMesh::AddPanelWithOpenings(double x0, double y0, double x1, double y1,
                                        const std::vector<Eigen::Vector4d>& openings, const RigidTransform& to_scene,
                                        int element) {
  std::vector<double> xs = {x0, x1}, ys = {y0, y1};
  for (const auto& o : openings) {
    xs.push_back(std::clamp(o[0], x0, x1));
    xs.push_back(std::clamp(o[2], x0, x1));
    ys.push_back(std::clamp(o[1], y0, y1));
    ys.push_back(std::clamp(o[3], y0, y1));
  }
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::sort(ys.begin(), ys.end());
  ys.erase(std::unique(ys.begin(), ys.end()), ys.end());
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
    for (std::size_t j = 0; j + 1 < ys.size(); ++j) {
      const double cx = 0.5 * (xs[i] + xs[i + 1]), cy = 0.5 * (ys[j] + ys[j + 1]);
      const bool open = std::any_of(openings.begin(), openings.end(), [&](const Eigen::Vector4d& o) {
        return cx > o[0] && cx < o[2] && cy > o[1] && cy < o[3];
      });
      if (open) continue;
      AddQuad({xs[i], ys[j], 0}, {xs[i + 1], ys[j], 0}, {xs[i + 1], ys[j + 1], 0}, {xs[i], ys[j + 1], 0}, to_scene,
              element);
    }
  }
}

void LabelledMesh::AddPlateWithHoles(double x0, double y0, double x1, double y1, double thickness,
                                     const std::vector<Eigen::Vector3d>& holes, double tile,
                                     const RigidTransform& to_scene, int element) {
  // The plate's top is the panel with each hole's tile cut out; each tile is a ring between its
  // square border and the circle, with the same number of vertices on both.
  std::vector<Eigen::Vector4d> tiles;
  for (const auto& h : holes) tiles.emplace_back(h.x() - tile / 2, h.y() - tile / 2, h.x() + tile / 2, h.y() + tile / 2);
  AddPanelWithOpenings(x0, y0, x1, y1, tiles, to_scene, element);
  constexpr int kPerSide = 12;
  constexpr int kSegments = 4 * kPerSide;
  for (const auto& h : holes) {
    std::vector<Eigen::Vector2d> square, circle;
    for (int s = 0; s < kSegments; ++s) {
      // Square border walked counter-clockwise from the (+x, -y) corner region, parametrised by
      // angle so that square and circle vertices correspond.
      const double a = 2.0 * std::numbers::pi * (s + 0.5) / kSegments - std::numbers::pi / 4;
      const Eigen::Vector2d dir(std::cos(a), std::sin(a));
      const double scale = (tile / 2) / std::max(std::abs(dir.x()), std::abs(dir.y()));
      square.push_back(h.head<2>() + scale * dir);
      circle.push_back(h.head<2>() + h.z() * dir);
    }
    // Square corners are not on the angular samples: add them as fan triangles to keep the
    // tile's border straight.
    for (int s = 0; s < kSegments; ++s) {
      const int t = (s + 1) % kSegments;
      const Eigen::Vector3d sq0(square[s].x(), square[s].y(), 0), sq1(square[t].x(), square[t].y(), 0);
      const Eigen::Vector3d c0(circle[s].x(), circle[s].y(), 0), c1(circle[t].x(), circle[t].y(), 0);
      if (s % kPerSide == kPerSide - 1) {
        // sq0 and sq1 lie on two sides of a corner.
        const int corner = s / kPerSide;  // 0: (+x,+y) ... walking counter-clockwise
        const double cx = (corner == 0 || corner == 3) ? tile / 2 : -tile / 2;
        const double cy = (corner == 0 || corner == 1) ? tile / 2 : -tile / 2;
        const Eigen::Vector3d k(h.x() + cx, h.y() + cy, 0);
        AddTriangle(sq0, k, c0, to_scene, element);
        AddTriangle(k, sq1, c1, to_scene, element);
        AddTriangle(k, c1, c0, to_scene, element);
      } else {
        AddQuad(sq0, sq1, c1, c0, to_scene, element);
      }
      // The hole's wall, facing the hole's axis.
      AddQuad(c0, c1, {c1.x(), c1.y(), -thickness}, {c0.x(), c0.y(), -thickness}, to_scene, element);
    }
  }
  // Plate sides.
  AddQuad({x0, y0, -thickness}, {x1, y0, -thickness}, {x1, y0, 0}, {x0, y0, 0}, to_scene, element);
  AddQuad({x1, y0, -thickness}, {x1, y1, -thickness}, {x1, y1, 0}, {x1, y0, 0}, to_scene, element);
  AddQuad({x1, y1, -thickness}, {x0, y1, -thickness}, {x0, y1, 0}, {x1, y1, 0}, to_scene, element);
  AddQuad({x0, y1, -thickness}, {x0, y0, -thickness}, {x0, y0, 0}, {x0, y1, 0}, to_scene, element);
}

}  // namespace symscan::eval
