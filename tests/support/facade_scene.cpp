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
  int element = -1;
  bool occluder = false;       // protrudes in front of the wall: may shadow other quads
  double area() const { return u.cross(v).norm(); }
  // Ray-parameter of the hit of s + t d (t in (0, t_max)), or -1.
  double Hit(const Eigen::Vector3d& s, const Eigen::Vector3d& d, double t_max) const {
    const double den = n.dot(d);
    if (std::fabs(den) < 1e-12) return -1;
    const double t = n.dot(o - s) / den;
    if (t <= 1e-6 || t >= t_max) return -1;
    const Eigen::Vector3d p = s + t * d - o;
    const double a = p.dot(u) / u.squaredNorm(), b = p.dot(v) / v.squaredNorm();
    return a >= 0 && a <= 1 && b >= 0 && b <= 1 ? t : -1;
  }
};

void AddBox(std::vector<Quad>& q, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int element, bool occluder) {
  const Eigen::Vector3d d = hi - lo;
  const Eigen::Vector3d X(d.x(), 0, 0), Y(0, d.y(), 0), Z(0, 0, d.z());
  q.push_back({lo, X, Z, -Eigen::Vector3d::UnitY(), element, occluder});
  q.push_back({lo + Y, X, Z, Eigen::Vector3d::UnitY(), element, occluder});
  q.push_back({lo, Y, Z, -Eigen::Vector3d::UnitX(), element, occluder});
  q.push_back({lo + X, Y, Z, Eigen::Vector3d::UnitX(), element, occluder});
  q.push_back({lo, X, Y, -Eigen::Vector3d::UnitZ(), element, occluder});
  q.push_back({lo + Z, X, Y, Eigen::Vector3d::UnitZ(), element, occluder});
}

struct Opening {
  double x0, x1, z0, z1, depth;
  int element;
  bool sill;
};

// One building's quads (wall, openings, frames, sills, balconies, cornice) with its left edge at
// x = x_offset; appends its elements to `scene` (offsets from the first instance of the same
// design and type, `first`: one slot per design x type).
void AddFacadeQuads(const FacadeOptions& o, double x_offset, int design, std::mt19937_64& rng, FacadeScene& scene,
                    std::vector<Quad>& quads, std::vector<Eigen::Vector3d>& first) {
  std::uniform_real_distribution<double> u01(0, 1);
  const double W = o.windows_per_floor * o.bay_width, H = o.floors * o.floor_height;
  const double fw = o.frame_width, fd = o.frame_depth;
  std::vector<Opening> openings;
  const std::size_t first_element = scene.elements.size();
  if (first.size() < 4 * static_cast<std::size_t>(design + 1)) first.resize(4 * static_cast<std::size_t>(design + 1), Eigen::Vector3d::Constant(NAN));
  auto add_element = [&](FacadeElementType type, const Eigen::Vector3d& anchor) {
    auto& f = first[4 * static_cast<std::size_t>(design) + static_cast<std::size_t>(type)];
    if (std::isnan(f.x())) f = anchor;
    scene.elements.push_back({type, anchor - f, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), design});
    return static_cast<int>(scene.elements.size()) - 1;
  };
  const int door_bay = o.windows_per_floor / 2;
  for (int f = 0; f < o.floors; ++f)
    for (int w = 0; w < o.windows_per_floor; ++w) {
      const double cx = x_offset + (w + 0.5) * o.bay_width, base = f * o.floor_height;
      if (f == 0 && o.second_type) {
        if (w == door_bay) {
          const int e = add_element(FacadeElementType::kDoor, {cx, 0, base});
          openings.push_back({cx - 0.55, cx + 0.55, base, base + 2.3, 0.15, e, false});
        } else {
          const int e = add_element(FacadeElementType::kGroundWindow, {cx, 0, base});
          openings.push_back({cx - 0.45, cx + 0.45, base + 0.5, base + 2.4, o.recess_depth, e, false});
        }
        continue;
      }
      const bool balcony = f > 0 && u01(rng) < o.balcony_fraction;
      const int e = add_element(balcony ? FacadeElementType::kBalconyWindow : FacadeElementType::kWindow, {cx, 0, base});
      const double z0 = base + 0.9;
      openings.push_back({cx - o.window_width / 2, cx + o.window_width / 2, z0, z0 + o.window_height, o.recess_depth, e,
                          !balcony});
      if (balcony) {
        // Slab at the window's foot, parapet along its front edge.
        const double bw = o.window_width + 0.6, bd = 0.9;
        AddBox(quads, {cx - bw / 2, -bd, z0 - fw - 0.15}, {cx + bw / 2, 0, z0 - fw}, e, true);
        AddBox(quads, {cx - bw / 2, -bd, z0 - fw}, {cx + bw / 2, -bd + 0.06, z0 - fw + 0.9}, e, true);
      }
    }
  // Wall: the plane minus the openings, as a grid of quads on the openings' coordinates.
  std::vector<double> xs = {x_offset, x_offset + W}, zs = {0.0, H};
  for (const auto& op : openings) xs.push_back(op.x0), xs.push_back(op.x1), zs.push_back(op.z0), zs.push_back(op.z1);
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::sort(zs.begin(), zs.end());
  zs.erase(std::unique(zs.begin(), zs.end()), zs.end());
  for (std::size_t i = 0; i + 1 < xs.size(); ++i)
    for (std::size_t k = 0; k + 1 < zs.size(); ++k) {
      const double cx = 0.5 * (xs[i] + xs[i + 1]), cz = 0.5 * (zs[k] + zs[k + 1]);
      bool hole = false;
      for (const auto& op : openings) hole = hole || (cx > op.x0 && cx < op.x1 && cz > op.z0 && cz < op.z1);
      if (!hole)
        quads.push_back({{xs[i], 0, zs[k]}, {xs[i + 1] - xs[i], 0, 0}, {0, 0, zs[k + 1] - zs[k]}, -Eigen::Vector3d::UnitY(), -1, false});
    }
  for (const auto& op : openings) {
    const double w = op.x1 - op.x0, h = op.z1 - op.z0, D = op.depth;
    const int e = op.element;
    // Reveals (normals into the opening) and the pane at depth D; no bottom reveal for a door.
    quads.push_back({{op.x0, 0, op.z0}, {0, D, 0}, {0, 0, h}, Eigen::Vector3d::UnitX(), e, false});
    quads.push_back({{op.x1, 0, op.z0}, {0, D, 0}, {0, 0, h}, -Eigen::Vector3d::UnitX(), e, false});
    if (op.z0 > 1e-9) quads.push_back({{op.x0, 0, op.z0}, {w, 0, 0}, {0, D, 0}, Eigen::Vector3d::UnitZ(), e, false});
    quads.push_back({{op.x0, 0, op.z1}, {w, 0, 0}, {0, D, 0}, -Eigen::Vector3d::UnitZ(), e, false});
    quads.push_back({{op.x0, D, op.z0}, {w, 0, 0}, {0, 0, h}, -Eigen::Vector3d::UnitY(), e, false});
    // Frame bars protruding fd in front of the wall (the top one is the lintel).
    AddBox(quads, {op.x0 - fw, -fd, op.z1}, {op.x1 + fw, 0, op.z1 + fw}, e, true);
    if (op.z0 > 1e-9) AddBox(quads, {op.x0 - fw, -fd, op.z0 - fw}, {op.x1 + fw, 0, op.z0}, e, true);
    AddBox(quads, {op.x0 - fw, -fd, op.z0}, {op.x0, 0, op.z1}, e, true);
    AddBox(quads, {op.x1, -fd, op.z0}, {op.x1 + fw, 0, op.z1}, e, true);
    if (op.sill)
      AddBox(quads, {op.x0 - o.sill_overhang, -o.sill_depth, op.z0 - fw - o.sill_height},
             {op.x1 + o.sill_overhang, 0, op.z0 - fw}, e, true);
  }
  if (o.cornice) AddBox(quads, {x_offset - 0.1, -0.35, H - 0.45}, {x_offset + W + 0.1, 0, H - 0.15}, -1, true);
  // Element bounding boxes (the generator's ground truth for "which points belong to it").
  for (std::size_t i = first_element; i < scene.elements.size(); ++i) {
    scene.elements[i].lo = Eigen::Vector3d::Constant(1e30);
    scene.elements[i].hi = Eigen::Vector3d::Constant(-1e30);
  }
  for (const Quad& q : quads) {
    if (q.element < static_cast<int>(first_element)) continue;
    auto& el = scene.elements[static_cast<std::size_t>(q.element)];
    const Eigen::Vector3d corners[4] = {q.o, q.o + q.u, q.o + q.v, q.o + q.u + q.v};
    for (const Eigen::Vector3d& c : corners) {
      el.lo = el.lo.cwiseMin(c);
      el.hi = el.hi.cwiseMax(c);
    }
  }
}

struct ScanSetup {
  std::size_t points = 0;
  std::vector<Eigen::Vector3d> stations;
  double x_min = 0, x_max = 0;  // extent of the facades along the street
  double reference_range = 12;  // range at which the density falls off from 1
  double noise = 0;
};

// Samples `quads` from the stations (density ~ cos(incidence) / range^2, occlusion by the
// scene's trunks and by occluder quads, Gaussian range noise) into scene.cloud / scene.label.
void SampleScan(const std::vector<Quad>& quads, const ScanSetup& setup, std::mt19937_64& rng, FacadeScene& scene) {
  std::uniform_real_distribution<double> u01(0, 1);
  const auto& stations = setup.stations;
  auto faces = [](const Quad& q, const Eigen::Vector3d& station) {
    return q.n.dot(station - (q.o + 0.5 * (q.u + q.v))) > 0;
  };
  std::vector<Quad> visible, occluders;
  for (const auto& q : quads) {
    bool seen = false;
    for (const auto& st : stations) seen = seen || faces(q, st);
    if (seen && q.area() > 0) visible.push_back(q);
    if (q.occluder) occluders.push_back(q);
  }
  // Occluders binned by x (a ray crosses the protrusion zone, y in [-1, 0], within a small
  // x range near its target point).
  const double bin = 0.5, x_lo = setup.x_min - 1;
  const int nbins = static_cast<int>(std::ceil((setup.x_max - setup.x_min + 2) / bin)) + 1;
  std::vector<std::vector<std::uint32_t>> bins(static_cast<std::size_t>(nbins));
  auto bin_of = [&](double x) { return std::clamp(static_cast<int>(std::floor((x - x_lo) / bin)), 0, nbins - 1); };
  for (std::uint32_t i = 0; i < occluders.size(); ++i) {
    const Quad& q = occluders[i];
    const double x0 = std::min({q.o.x(), q.o.x() + q.u.x(), q.o.x() + q.v.x()});
    const double x1 = std::max({q.o.x(), q.o.x() + q.u.x() + q.v.x(), q.o.x() + q.u.x(), q.o.x() + q.v.x()});
    for (int b = bin_of(x0); b <= bin_of(x1); ++b) bins[static_cast<std::size_t>(b)].push_back(i);
  }
  std::vector<double> cdf(visible.size());
  double total = 0;
  for (std::size_t i = 0; i < visible.size(); ++i) cdf[i] = total += visible[i].area();
  std::normal_distribution<double> noise(0, setup.noise);
  scene.cloud.positions.reserve(setup.points);
  scene.label.reserve(setup.points);
  // A registered multi-station scan keeps no per-point scanner position.
  if (stations.size() == 1) scene.cloud.scanner_position = stations[0];
  const double r_ref = setup.reference_range;
  std::uniform_int_distribution<int> pick_station(0, static_cast<int>(stations.size()) - 1);
  while (scene.cloud.positions.size() < setup.points) {
    const Eigen::Vector3d& scanner = stations[static_cast<std::size_t>(pick_station(rng))];
    const double r = u01(rng) * total;
    const auto qi = static_cast<std::size_t>(std::lower_bound(cdf.begin(), cdf.end(), r) - cdf.begin());
    const Quad& q = visible[std::min(qi, visible.size() - 1)];
    const Eigen::Vector3d p = q.o + u01(rng) * q.u + u01(rng) * q.v;
    if (!faces(q, scanner)) continue;
    Eigen::Vector3d ray = p - scanner;
    const double range = ray.norm();
    ray /= range;
    // Scanner density: ~ cos(incidence) / range^2 (angular sampling).
    const double accept = std::min(1.0, std::fabs(q.n.dot(ray)) * (r_ref * r_ref) / (range * range));
    if (u01(rng) > accept) continue;
    bool blocked = false;
    for (const Trunk& t : scene.trunks) {
      // Closest approach of the ray to the trunk axis, in the ground plane.
      const Eigen::Vector2d s2(scanner.x(), scanner.y()), d2(ray.x(), ray.y()), c2(t.x, t.y);
      const double tt = (c2 - s2).dot(d2) / std::max(1e-12, d2.squaredNorm());
      if (tt > 0 && tt < range && (s2 + tt * d2 - c2).norm() < t.radius) blocked = true;
    }
    if (!blocked) {
      // Where the ray crosses y = -1 .. its target: the protrusion zone.
      const double t_zone = (-1.0 - scanner.y()) / ray.y();
      const double xa = scanner.x() + t_zone * ray.x();
      for (int b = bin_of(std::min(xa, p.x())); b <= bin_of(std::max(xa, p.x())) && !blocked; ++b)
        for (std::uint32_t i : bins[static_cast<std::size_t>(b)]) {
          const Quad& oq = occluders[i];
          if (oq.Hit(scanner, ray, range - 1e-5) > 0) {
            blocked = true;
            break;
          }
        }
    }
    if (blocked) {
      ++scene.occluded;
      continue;
    }
    scene.cloud.positions.push_back((p + noise(rng) * ray).cast<float>());
    scene.label.push_back(q.element);
  }
}

// Stations evenly spread along x in [0, length] at the same distance and height, trees between
// them and the wall, then the scan.
void ScanAlong(const std::vector<Quad>& quads, double length, std::size_t points, int stations, int trees, double distance,
               double height, double noise, std::mt19937_64& rng, FacadeScene& scene) {
  std::uniform_real_distribution<double> u01(0, 1);
  ScanSetup setup{.points = points, .stations = {}, .x_min = 0, .x_max = length, .reference_range = distance, .noise = noise};
  for (int s = 0; s < stations; ++s) setup.stations.emplace_back(length * (s + 0.5) / stations, -distance, height);
  for (int t = 0; t < trees; ++t)
    scene.trunks.push_back({length * (t + 0.7) / (trees + 0.4), -3.0 - 2.0 * u01(rng), 0.25 + 0.1 * u01(rng)});
  SampleScan(quads, setup, rng, scene);
}

}  // namespace

FacadeScene GenerateFacadeScene(const FacadeOptions& o) {
  FacadeScene scene;
  std::mt19937_64 rng(o.seed);
  std::vector<Quad> quads;
  std::vector<Eigen::Vector3d> first;
  AddFacadeQuads(o, 0, 0, rng, scene, quads, first);
  const double W = o.windows_per_floor * o.bay_width;
  ScanAlong(quads, W, o.points, o.stations, o.trees, o.scanner_distance, o.scanner_height, o.noise, rng, scene);
  return scene;
}

FacadeScene GenerateStreetScene(const StreetOptions& o) {
  FacadeScene scene;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u01(0, 1);
  // Three building designs: the facade scene's, a taller one with wide bays and big windows
  // (no balconies), and a narrow-bay one without shops (no door, more balconies).
  FacadeOptions designs[3];
  designs[1].floor_height = 3.4, designs[1].bay_width = 3.0, designs[1].window_width = 1.4, designs[1].window_height = 2.0;
  designs[1].recess_depth = 0.2, designs[1].balcony_fraction = 0;
  designs[2].floor_height = 2.8, designs[2].bay_width = 2.0, designs[2].window_width = 1.0, designs[2].window_height = 1.4;
  designs[2].recess_depth = 0.3, designs[2].balcony_fraction = 0.4, designs[2].second_type = false;
  std::vector<Quad> quads;
  std::vector<Eigen::Vector3d> first;
  double x = 0;
  for (int b = 0; b < o.buildings; ++b) {
    const int design = b % 3;
    FacadeOptions fo = designs[design];
    fo.floors = o.min_floors + static_cast<int>(u01(rng) * (o.max_floors - o.min_floors + 1));
    fo.windows_per_floor = o.min_bays + static_cast<int>(u01(rng) * (o.max_bays - o.min_bays + 1));
    AddFacadeQuads(fo, x, design, rng, scene, quads, first);
    x += fo.windows_per_floor * fo.bay_width + 0.5 + 1.5 * u01(rng);  // a gap to the next building
  }
  ScanAlong(quads, x, o.points, o.stations, o.trees, o.scanner_distance, o.scanner_height, o.noise, rng, scene);
  return scene;
}

PointCloud GenerateFacade(const FacadeOptions& options) { return GenerateFacadeScene(options).cloud; }

}  // namespace symscan::testing
