#include "tests/support/glyph_plate.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "tests/support/synthetic_shapes.h"

namespace symscan::testing {
namespace {

using Polygon = std::vector<Eigen::Vector2d>;

// Hand-made irregular polygons (counter-clockwise, in units of the glyph size): every corner
// angle and edge length differs, so a glyph has no repeated part and no mirror symmetry.
Polygon GlyphPolygon(int type, double size) {
  static const double kA[][2] = {{0.50, 0.00}, {0.22, 0.33}, {-0.12, 0.46}, {-0.46, 0.12}, {-0.30, -0.28}, {0.06, -0.12}, {0.24, -0.46}};
  static const double kB[][2] = {{0.46, 0.18}, {0.02, 0.48}, {-0.38, 0.30}, {-0.18, -0.02}, {-0.46, -0.40}, {0.30, -0.34}};
  Polygon poly;
  if (type == 0) {
    for (const auto& v : kA) poly.emplace_back(size * v[0], size * v[1]);
  } else {
    for (const auto& v : kB) poly.emplace_back(size * v[0], size * v[1]);
  }
  return poly;
}

bool Inside(const Polygon& poly, const Eigen::Vector2d& p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& a = poly[i];
    const auto& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) in = !in;
  }
  return in;
}

}  // namespace

GlyphPlate GenerateGlyphPlate(const GlyphPlateOptions& o) {
  GlyphPlate out;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u01(0, 1);
  std::uniform_real_distribution<double> jit(-0.1, 0.1);
  const int n = 2 * o.copies_per_type;
  const int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const double cell = 1.35 * o.glyph_size;
  int holes_left = o.holes;
  for (int i = 0; i < n; ++i) {
    GlyphInstance g;
    g.type = i % 2;
    const bool mirrored = (i / 2) < o.mirrored_per_type;
    if (g.type == 0 && !mirrored && holes_left > 0 && i / 2 == o.copies_per_type - 1) {
      g.has_hole = true;
      --holes_left;
    }
    const double angle = 2 * M_PI * u01(rng);
    const Eigen::Vector3d centre((i % cols + 0.5) * cell + 0.08 * cell * (u01(rng) - 0.5),
                                 (i / cols + 0.5) * cell + 0.08 * cell * (u01(rng) - 0.5), 0);
    Eigen::Matrix3d lin = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    if (mirrored) lin = lin * Eigen::Vector3d(-1, 1, 1).asDiagonal();
    g.transform = *RigidTransform::FromLinearTranslation(lin, centre);
    out.instances.push_back(g);
  }
  const int rows = (n + cols - 1) / cols;
  const double W = cols * cell, H = rows * cell;
  const Polygon polys[2] = {GlyphPolygon(0, o.glyph_size), GlyphPolygon(1, o.glyph_size)};
  const Eigen::Vector2d hole_centre(0.0, 0.0);
  const double hole_radius = 0.12 * o.glyph_size;
  auto in_hole = [&](const GlyphInstance& g, const Eigen::Vector3d& local) {
    return g.has_hole && (local.head<2>() - hole_centre).norm() < hole_radius;
  };
  // Plate (z = 0) outside every footprint.
  PointCloud plate = SamplePlane(W, H, {.spacing = o.spacing, .seed = o.seed + 1});
  for (std::size_t i = 0; i < plate.size(); ++i) {
    const Eigen::Vector3d p = plate.positions[i].cast<double>();
    bool covered = false;
    for (const auto& g : out.instances) covered = covered || Inside(polys[g.type], g.transform.Inverse().Apply(p).head<2>());
    if (covered) continue;
    out.cloud.positions.push_back(plate.positions[i]);
    out.cloud.normals.push_back(plate.normals[i]);
    out.label.push_back(-1);
  }
  // Prisms: top face and side walls, each copy sampled independently.
  for (std::size_t gi = 0; gi < out.instances.size(); ++gi) {
    const GlyphInstance& g = out.instances[gi];
    const Polygon& poly = polys[g.type];
    std::mt19937_64 srng(o.seed + 1000 * (gi + 1));
    auto emit = [&](const Eigen::Vector3d& local, const Eigen::Vector3d& normal) {
      if (in_hole(g, local)) return;
      out.cloud.positions.push_back(g.transform.Apply(local).cast<float>());
      out.cloud.normals.push_back(g.transform.ApplyToVector(normal).normalized().cast<float>());
      out.label.push_back(static_cast<int>(gi));
    };
    const int m = static_cast<int>(std::ceil(o.glyph_size / o.spacing)) + 2;
    for (int a = -m / 2; a <= m / 2; ++a)
      for (int b = -m / 2; b <= m / 2; ++b) {
        const Eigen::Vector2d q((a + jit(srng)) * o.spacing, (b + jit(srng)) * o.spacing);
        if (Inside(poly, q)) emit(Eigen::Vector3d(q.x(), q.y(), o.height), Eigen::Vector3d::UnitZ());
      }
    for (std::size_t e = 0; e < poly.size(); ++e) {
      const Eigen::Vector2d a = poly[e], b = poly[(e + 1) % poly.size()];
      const Eigen::Vector2d d = b - a;
      const Eigen::Vector3d nrm(d.y(), -d.x(), 0);  // outward for counter-clockwise polygons
      const int nu = std::max(1, static_cast<int>(std::round(d.norm() / o.spacing)));
      const int nv = std::max(1, static_cast<int>(std::round(o.height / o.spacing)));
      for (int i = 0; i < nu; ++i)
        for (int k = 0; k < nv; ++k) {
          const double s = std::clamp((i + 0.5 + jit(srng)) / nu, 0.0, 1.0), t = std::clamp((k + 0.5 + jit(srng)) / nv, 0.0, 1.0);
          const Eigen::Vector2d q = a + s * d;
          emit(Eigen::Vector3d(q.x(), q.y(), t * o.height), nrm.normalized());
        }
    }
  }
  AddNormalNoise(out.cloud, o.noise, o.seed + 7);
  return out;
}

}  // namespace symscan::testing
