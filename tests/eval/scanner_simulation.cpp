#include "tests/eval/scanner_simulation.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <tbb/parallel_for.h>

#include "tests/eval/triangle_bvh.h"

namespace symscan::eval {
namespace {

struct Return {
  Eigen::Vector3f position, truth;
  int element = -1;
};

// A generator per (station, row): the scan is the same for any thread count.
std::mt19937_64 RowGenerator(std::uint64_t seed, std::size_t station, std::size_t row) {
  std::seed_seq seq{seed, static_cast<std::uint64_t>(station), static_cast<std::uint64_t>(row), std::uint64_t{0x5ca9}};
  return std::mt19937_64(seq);
}

// The point of face f closest to q.
Eigen::Vector3d ClosestOnFace(const TriangleMesh& m, std::size_t f, const Eigen::Vector3d& q) {
  const Eigen::Vector3d a = m.vertices[m.faces[f][0]].cast<double>(), b = m.vertices[m.faces[f][1]].cast<double>(),
                        c = m.vertices[m.faces[f][2]].cast<double>();
  Eigen::Vector3d n = (b - a).cross(c - a);
  if (n.squaredNorm() == 0) return a;
  n.normalize();
  const Eigen::Vector3d p = q - n.dot(q - a) * n;
  // Inside the triangle: the projection; otherwise the nearest point of the three edges.
  const auto inside = [&](const Eigen::Vector3d& x, const Eigen::Vector3d& y) { return n.dot((y - x).cross(p - x)) >= 0; };
  if (inside(a, b) && inside(b, c) && inside(c, a)) return p;
  Eigen::Vector3d best = a;
  double best_d = 1e300;
  for (const auto& [x, y] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
    const double t = std::clamp((q - x).dot(y - x) / std::max(1e-300, (y - x).squaredNorm()), 0.0, 1.0);
    const Eigen::Vector3d e = x + t * (y - x);
    if ((e - q).squaredNorm() < best_d) best_d = (e - q).squaredNorm(), best = e;
  }
  return best;
}

}  // namespace

SimulatedScan SimulateScan(const LabelledMesh& scene, const ScannerOptions& options) {
  SimulatedScan out;
  out.cloud.origin = scene.mesh.origin;
  if (scene.mesh.faces.empty() || options.stations.empty() || !(options.angular_step > 0)) return out;
  const TriangleBvh bvh(scene.mesh);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& v : scene.mesh.vertices) {
    lo = lo.cwiseMin(v.cast<double>());
    hi = hi.cwiseMax(v.cast<double>());
  }
  const double cos_max = std::cos(options.max_incidence_deg * std::numbers::pi / 180.0);
  for (std::size_t s = 0; s < options.stations.size(); ++s) {
    const Eigen::Vector3d o = options.stations[s];
    // Angular window: every vertex and, per face, its point closest to the station (a floor
    // under the station reaches -90 deg there), in azimuth unwrapped around the direction to
    // the bounds' centre.
    const Eigen::Vector3d centre = 0.5 * (lo + hi) - o;
    const double az0 = std::atan2(centre.y(), centre.x());
    double az_min = 1e9, az_max = -1e9, el_min = 1e9, el_max = -1e9;
    const auto extend = [&](const Eigen::Vector3d& p) {
      const Eigen::Vector3d d = p - o;
      const double h = std::hypot(d.x(), d.y());
      if (h > 1e-9) {
        const double az = std::remainder(std::atan2(d.y(), d.x()) - az0, 2 * std::numbers::pi);
        az_min = std::min(az_min, az), az_max = std::max(az_max, az);
      }
      const double el = std::atan2(d.z(), h);
      el_min = std::min(el_min, el), el_max = std::max(el_max, el);
    };
    for (const auto& v : scene.mesh.vertices) extend(v.cast<double>());
    for (std::size_t f = 0; f < scene.mesh.faces.size(); ++f) extend(ClosestOnFace(scene.mesh, f, o));
    if (az_max - az_min > 1.9 * std::numbers::pi) az_min = -std::numbers::pi, az_max = std::numbers::pi;
    el_min = std::max(-0.5 * std::numbers::pi, el_min - 2 * options.angular_step);
    el_max = std::min(0.5 * std::numbers::pi, el_max + 2 * options.angular_step);
    az_min -= 2 * options.angular_step, az_max += 2 * options.angular_step;
    const auto rows = static_cast<std::size_t>(std::ceil((el_max - el_min) / options.angular_step)) + 1;
    const auto cols = static_cast<std::size_t>(std::ceil((az_max - az_min) / options.angular_step)) + 1;
    std::vector<std::vector<Return>> per_row(rows);
    tbb::parallel_for(std::size_t{0}, rows, [&](std::size_t r) {
      auto gen = RowGenerator(options.seed, s, r);
      std::normal_distribution<double> noise(0.0, 1.0);
      std::uniform_real_distribution<double> uni(0.0, 1.0);
      const double el = el_min + static_cast<double>(r) * options.angular_step;
      for (std::size_t c = 0; c < cols; ++c) {
        const double az = az0 + az_min + static_cast<double>(c) * options.angular_step;
        const Eigen::Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        const double n_draw = noise(gen), u_draw = uni(gen);  // drawn for every ray: same stream per row
        const auto hit = bvh.Intersect(o, dir, 1e-6, options.max_range);
        if (!hit) continue;
        Eigen::Vector3d n = scene.mesh.FaceNormalScaled(hit->face).cast<double>();
        if (n.squaredNorm() == 0) continue;
        n.normalize();
        const double cos_inc = std::abs(n.dot(dir));
        if (cos_inc < cos_max) continue;
        // Returns thin out towards grazing incidence: the dropout rises to 1 at the cut-off.
        const double graze = (1.0 - cos_inc) / std::max(1e-9, 1.0 - cos_max);
        const double p_drop = options.dropout + (1.0 - options.dropout) * graze * graze * graze;
        if (u_draw < p_drop) continue;
        const Eigen::Vector3d truth = o + hit->t * dir;
        const Eigen::Vector3d measured = o + (hit->t + options.range_noise * n_draw) * dir;
        per_row[r].push_back({measured.cast<float>(), truth.cast<float>(), scene.face_element[hit->face]});
      }
    });
    for (auto& row : per_row) {
      for (const Return& ret : row) {
        out.cloud.positions.push_back(ret.position);
        out.true_position.push_back(ret.truth);
        out.element.push_back(ret.element);
        out.station.push_back(static_cast<int>(s));
      }
    }
  }
  if (options.holes > 0 && !out.cloud.positions.empty()) {
    std::mt19937_64 gen(options.seed ^ 0x401e5ULL);
    std::uniform_int_distribution<std::size_t> pick(0, out.cloud.positions.size() - 1);
    std::vector<Eigen::Vector3f> centres;
    for (int h = 0; h < options.holes; ++h) centres.push_back(out.true_position[pick(gen)]);
    const auto r2 = static_cast<float>(options.hole_radius * options.hole_radius);
    std::size_t kept = 0;
    for (std::size_t i = 0; i < out.cloud.positions.size(); ++i) {
      const bool in_hole = std::any_of(centres.begin(), centres.end(), [&](const Eigen::Vector3f& c) {
        return (out.true_position[i] - c).squaredNorm() < r2;
      });
      if (in_hole) continue;
      out.cloud.positions[kept] = out.cloud.positions[i];
      out.true_position[kept] = out.true_position[i];
      out.element[kept] = out.element[i];
      out.station[kept] = out.station[i];
      ++kept;
    }
    out.cloud.positions.resize(kept);
    out.true_position.resize(kept);
    out.element.resize(kept);
    out.station.resize(kept);
  }
  return out;
}

}  // namespace symscan::eval
