#include "tests/support/glyph_plate.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "tests/support/synthetic_shapes.h"

namespace symscan::testing {
namespace {

struct Box {
  Eigen::Vector3d lo, hi;
  bool Contains(const Eigen::Vector3d& p, double eps) const {
    return (p.array() > lo.array() + eps).all() && (p.array() < hi.array() - eps).all();
  }
  bool Touches(const Eigen::Vector3d& p, double eps) const {
    return (p.array() >= lo.array() - eps).all() && (p.array() <= hi.array() + eps).all();
  }
};

// Glyph boxes in the glyph frame (x right, y up, z out of the plate), size s, height h.
std::vector<Box> GlyphBoxes(int type, double s, double h) {
  const double w = s / 6;  // stroke width
  if (type == 0) {         // F
    return {{{0, 0, 0}, {w, s, h}}, {{w, s - w, 0}, {0.66 * s, s, h}}, {{w, 0.45 * s, 0}, {0.5 * s, 0.45 * s + w, h}}};
  }
  return {{{0, 0, 0}, {w, s, h}}, {{w, 0, 0}, {0.6 * s, w, h}}, {{0.6 * s - w, w, 0}, {0.6 * s, 0.3 * s, h}}};  // L with a hook
}

}  // namespace

GlyphPlate GenerateGlyphPlate(const GlyphPlateOptions& o) {
  GlyphPlate out;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u01(0, 1);
  const int n = 2 * o.copies_per_type;
  // Place copies on a jittered grid so they never overlap; rotation uniform in [0, 2 pi).
  const int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const double cell = 1.6 * o.glyph_size;
  for (int i = 0; i < n; ++i) {
    GlyphInstance g;
    g.type = i % 2;
    const bool mirrored = (i / 2) < o.mirrored_per_type;
    const double angle = 2 * M_PI * u01(rng);
    const Eigen::Vector3d centre((i % cols + 0.5) * cell + 0.1 * cell * (u01(rng) - 0.5),
                                 (i / cols + 0.5) * cell + 0.1 * cell * (u01(rng) - 0.5), 0);
    const Eigen::Matrix3d rot = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Matrix3d lin = rot;
    if (mirrored) lin = rot * Eigen::Vector3d(-1, 1, 1).asDiagonal();
    // Centre the glyph's footprint on `centre`.
    const Eigen::Vector3d local_centre(0.33 * o.glyph_size, 0.5 * o.glyph_size, 0);
    g.transform = *RigidTransform::FromLinearTranslation(lin, centre - lin * local_centre);
    out.instances.push_back(g);
  }
  const int rows = (n + cols - 1) / cols;
  const double W = cols * cell, H = rows * cell;
  const double eps = 0.25 * o.spacing;
  // Plate top (z = 0), minus glyph footprints.
  PointCloud plate = SamplePlane(W, H, {.spacing = o.spacing, .seed = o.seed + 1});
  for (std::size_t i = 0; i < plate.size(); ++i) {
    const Eigen::Vector3d p = plate.positions[i].cast<double>();
    bool covered = false;
    for (const auto& g : out.instances) {
      const Eigen::Vector3d q = g.transform.Inverse().Apply(p);
      for (const Box& b : GlyphBoxes(g.type, o.glyph_size, o.height))
        covered = covered || (q.x() > b.lo.x() && q.x() < b.hi.x() && q.y() > b.lo.y() && q.y() < b.hi.y());
    }
    if (covered) continue;
    out.cloud.positions.push_back(plate.positions[i]);
    out.cloud.normals.push_back(plate.normals[i]);
    out.label.push_back(-1);
  }
  // Glyph surfaces: box faces except the bottom, minus faces inside a sibling box. Every copy is
  // sampled independently (same density, different samples).
  for (std::size_t gi = 0; gi < out.instances.size(); ++gi) {
    const auto& g = out.instances[gi];
    const auto boxes = GlyphBoxes(g.type, o.glyph_size, o.height);
    for (std::size_t bi = 0; bi < boxes.size(); ++bi) {
      const Box& b = boxes[bi];
      PointCloud s = SampleBox(b.hi - b.lo, {.spacing = o.spacing, .seed = o.seed + 100 * gi + bi});
      for (std::size_t i = 0; i < s.size(); ++i) {
        const Eigen::Vector3d p = s.positions[i].cast<double>() + b.lo;
        if (p.z() < eps) continue;  // bottom face rests on the plate
        bool inside = false;
        for (std::size_t bj = 0; bj < boxes.size(); ++bj)
          if (bj != bi && boxes[bj].Touches(p, eps) && !(p.z() > o.height - eps)) {
            // On a shared wall between two boxes of the glyph: not a visible surface.
            const Eigen::Vector3d n = s.normals[i].cast<double>();
            inside = inside || boxes[bj].Contains(p + 2 * eps * n, 0);
          }
        if (inside) continue;
        out.cloud.positions.push_back(g.transform.Apply(p).cast<float>());
        out.cloud.normals.push_back(g.transform.ApplyToVector(s.normals[i].cast<double>()).normalized().cast<float>());
        out.label.push_back(static_cast<int>(gi));
      }
    }
  }
  AddNormalNoise(out.cloud, o.noise, o.seed + 7);
  return out;
}

}  // namespace symscan::testing
