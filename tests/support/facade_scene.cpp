#include "tests/support/facade_scene.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

namespace symscan::testing {
namespace {

struct Quad {
  Eigen::Vector3d o, u, v, n;  // corner, edges, outward normal
  double area() const { return u.cross(v).norm(); }
};

// Axis-aligned box as quads; faces whose outward normal is listed in `skip` are omitted.
void AddBox(std::vector<Quad>& q, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Vector3d d = hi - lo;
  const Eigen::Vector3d X(d.x(), 0, 0), Y(0, d.y(), 0), Z(0, 0, d.z());
  q.push_back({lo, X, Z, -Eigen::Vector3d::UnitY()});
  q.push_back({lo + Y, X, Z, Eigen::Vector3d::UnitY()});
  q.push_back({lo, Y, Z, -Eigen::Vector3d::UnitX()});
  q.push_back({lo + X, Y, Z, Eigen::Vector3d::UnitX()});
  q.push_back({lo, X, Y, -Eigen::Vector3d::UnitZ()});
  q.push_back({lo + Z, X, Y, Eigen::Vector3d::UnitZ()});
}

}  // namespace

PointCloud GenerateFacade(const FacadeOptions& o) {
  // Wall plane y = 0, facing -y (toward the scanner); x along the facade, z up.
  std::vector<Quad> quads;
  const double W = o.windows_per_floor * o.bay_width, H = o.floors * o.floor_height;
  std::vector<double> xs = {0.0, W}, zs = {0.0, H};
  struct Opening { double x0, x1, z0, z1; };
  std::vector<Opening> openings;
  for (int f = 0; f < o.floors; ++f)
    for (int w = 0; w < o.windows_per_floor; ++w) {
      const double cx = (w + 0.5) * o.bay_width, z0 = f * o.floor_height + 0.9;
      Opening op{cx - o.window_width / 2, cx + o.window_width / 2, z0, z0 + o.window_height};
      openings.push_back(op);
      xs.push_back(op.x0), xs.push_back(op.x1), zs.push_back(op.z0), zs.push_back(op.z1);
    }
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::sort(zs.begin(), zs.end());
  zs.erase(std::unique(zs.begin(), zs.end()), zs.end());
  for (std::size_t i = 0; i + 1 < xs.size(); ++i)
    for (std::size_t k = 0; k + 1 < zs.size(); ++k) {
      const double cx = 0.5 * (xs[i] + xs[i + 1]), cz = 0.5 * (zs[k] + zs[k + 1]);
      bool hole = false;
      for (const auto& op : openings) hole = hole || (cx > op.x0 && cx < op.x1 && cz > op.z0 && cz < op.z1);
      if (!hole) quads.push_back({{xs[i], 0, zs[k]}, {xs[i + 1] - xs[i], 0, 0}, {0, 0, zs[k + 1] - zs[k]}, -Eigen::Vector3d::UnitY()});
    }
  const double D = o.recess_depth, fw = o.frame_width, fd = o.frame_depth;
  for (const auto& op : openings) {
    const double w = op.x1 - op.x0, h = op.z1 - op.z0;
    // Reveals (normals point into the opening) and the pane at depth D.
    quads.push_back({{op.x0, 0, op.z0}, {0, D, 0}, {0, 0, h}, Eigen::Vector3d::UnitX()});
    quads.push_back({{op.x1, 0, op.z0}, {0, D, 0}, {0, 0, h}, -Eigen::Vector3d::UnitX()});
    quads.push_back({{op.x0, 0, op.z0}, {w, 0, 0}, {0, D, 0}, Eigen::Vector3d::UnitZ()});
    quads.push_back({{op.x0, 0, op.z1}, {w, 0, 0}, {0, D, 0}, -Eigen::Vector3d::UnitZ()});
    quads.push_back({{op.x0, D, op.z0}, {w, 0, 0}, {0, 0, h}, -Eigen::Vector3d::UnitY()});
    // Frame: four bars protruding fd in front of the wall.
    AddBox(quads, {op.x0 - fw, -fd, op.z1}, {op.x1 + fw, 0, op.z1 + fw});
    AddBox(quads, {op.x0 - fw, -fd, op.z0 - fw}, {op.x1 + fw, 0, op.z0});
    AddBox(quads, {op.x0 - fw, -fd, op.z0}, {op.x0, 0, op.z1});
    AddBox(quads, {op.x1, -fd, op.z0}, {op.x1 + fw, 0, op.z1});
    // Sill below the frame.
    AddBox(quads, {op.x0 - o.sill_overhang, -o.sill_depth, op.z0 - fw - o.sill_height},
           {op.x1 + o.sill_overhang, 0, op.z0 - fw});
  }
  const Eigen::Vector3d scanner(W / 2, -o.scanner_distance, o.scanner_height);
  // Keep only quads facing the scanner.
  std::vector<Quad> visible;
  for (const auto& q : quads) {
    const Eigen::Vector3d c = q.o + 0.5 * (q.u + q.v);
    if (q.n.dot(scanner - c) > 0 && q.area() > 0) visible.push_back(q);
  }
  std::vector<double> cdf(visible.size());
  double total = 0;
  for (std::size_t i = 0; i < visible.size(); ++i) cdf[i] = total += visible[i].area();
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> noise(0, o.noise);
  PointCloud cloud;
  cloud.positions.reserve(o.points);
  cloud.scanner_position = scanner;
  const double r_ref = o.scanner_distance;
  while (cloud.positions.size() < o.points) {
    const double r = u01(rng) * total;
    const auto qi = static_cast<std::size_t>(std::lower_bound(cdf.begin(), cdf.end(), r) - cdf.begin());
    const Quad& q = visible[std::min(qi, visible.size() - 1)];
    const Eigen::Vector3d p = q.o + u01(rng) * q.u + u01(rng) * q.v;
    Eigen::Vector3d ray = p - scanner;
    const double range = ray.norm();
    ray /= range;
    // Scanner density: ~ cos(incidence) / range^2 (angular sampling).
    const double accept = std::min(1.0, std::fabs(q.n.dot(ray)) * (r_ref * r_ref) / (range * range));
    if (u01(rng) > accept) continue;
    cloud.positions.push_back((p + noise(rng) * ray).cast<float>());
  }
  return cloud;
}

}  // namespace symscan::testing
