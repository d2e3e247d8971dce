#include "tests/support/synthetic_shapes.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>

namespace symscan::testing {
namespace {

// Jittered grid on the parallelogram origin + s u + t v, s in [0,|u|], t in [0,|v|].
void SampleQuad(PointCloud& c, const Eigen::Vector3d& origin, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                const Eigen::Vector3d& normal, const SampleOptions& o, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> j(-o.jitter, o.jitter);
  const int nu = std::max(1, static_cast<int>(std::round(u.norm() / o.spacing)));
  const int nv = std::max(1, static_cast<int>(std::round(v.norm() / o.spacing)));
  for (int a = 0; a < nu; ++a)
    for (int b = 0; b < nv; ++b) {
      const double s = std::clamp((a + 0.5 + j(rng)) / nu, 0.0, 1.0), t = std::clamp((b + 0.5 + j(rng)) / nv, 0.0, 1.0);
      c.positions.push_back((origin + s * u + t * v).cast<float>());
      c.normals.push_back(normal.normalized().cast<float>());
    }
}

}  // namespace

void AddNormalNoise(PointCloud& cloud, double sigma, std::uint64_t seed) {
  if (sigma <= 0) return;
  std::mt19937_64 rng(seed ^ 0x5bd1e995u);
  std::normal_distribution<double> g(0.0, sigma);
  for (std::size_t i = 0; i < cloud.size(); ++i) cloud.positions[i] += static_cast<float>(g(rng)) * cloud.normals[i];
}

PointCloud SamplePlane(double width, double height, const SampleOptions& o) {
  PointCloud c;
  std::mt19937_64 rng(o.seed);
  SampleQuad(c, Eigen::Vector3d::Zero(), Eigen::Vector3d(width, 0, 0), Eigen::Vector3d(0, height, 0), Eigen::Vector3d::UnitZ(), o, rng);
  AddNormalNoise(c, o.noise, o.seed);
  return c;
}

PointCloud SampleBox(const Eigen::Vector3d& s, const SampleOptions& o) {
  PointCloud c;
  std::mt19937_64 rng(o.seed);
  const Eigen::Vector3d X(s.x(), 0, 0), Y(0, s.y(), 0), Z(0, 0, s.z()), O = Eigen::Vector3d::Zero();
  SampleQuad(c, O, Y, X, -Eigen::Vector3d::UnitZ(), o, rng);
  SampleQuad(c, Z, X, Y, Eigen::Vector3d::UnitZ(), o, rng);
  SampleQuad(c, O, X, Z, -Eigen::Vector3d::UnitY(), o, rng);
  SampleQuad(c, Y, Z, X, Eigen::Vector3d::UnitY(), o, rng);
  SampleQuad(c, O, Z, Y, -Eigen::Vector3d::UnitX(), o, rng);
  SampleQuad(c, X, Y, Z, Eigen::Vector3d::UnitX(), o, rng);
  AddNormalNoise(c, o.noise, o.seed);
  return c;
}

PointCloud SampleCylinder(double r, double h, bool capped, const SampleOptions& o) {
  PointCloud c;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> j(-o.jitter, o.jitter);
  const int na = std::max(8, static_cast<int>(std::round(2 * M_PI * r / o.spacing)));
  const int nz = std::max(1, static_cast<int>(std::round(h / o.spacing)));
  for (int a = 0; a < na; ++a)
    for (int k = 0; k < nz; ++k) {
      const double phi = 2 * M_PI * (a + 0.5 + j(rng)) / na, z = std::clamp((k + 0.5 + j(rng)) / nz, 0.0, 1.0) * h;
      c.positions.emplace_back(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)), static_cast<float>(z));
      c.normals.emplace_back(static_cast<float>(std::cos(phi)), static_cast<float>(std::sin(phi)), 0.0f);
    }
  if (capped) {
    // Concentric rings keep the cap spacing uniform.
    const int nr = std::max(1, static_cast<int>(std::round(r / o.spacing)));
    for (int cap = 0; cap < 2; ++cap)
      for (int ring = 0; ring < nr; ++ring) {
        const double rr = r * (ring + 0.5) / nr;
        const int n = std::max(1, static_cast<int>(std::round(2 * M_PI * rr / o.spacing)));
        for (int a = 0; a < n; ++a) {
          const double phi = 2 * M_PI * (a + 0.5 + j(rng)) / n;
          const double rj = std::clamp(rr + j(rng) * o.spacing, 0.0, r);
          c.positions.emplace_back(static_cast<float>(rj * std::cos(phi)), static_cast<float>(rj * std::sin(phi)),
                                   static_cast<float>(cap == 0 ? 0.0 : h));
          c.normals.emplace_back(0.0f, 0.0f, cap == 0 ? -1.0f : 1.0f);
        }
      }
  }
  AddNormalNoise(c, o.noise, o.seed);
  return c;
}

PointCloud SampleSphere(double r, const SampleOptions& o) {
  PointCloud c;
  // Fibonacci sphere: near-uniform spacing.
  const int n = std::max(20, static_cast<int>(std::round(4 * M_PI * r * r / (o.spacing * o.spacing))));
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, rr = std::sqrt(1 - z * z), phi = golden * i;
    const Eigen::Vector3d d(rr * std::cos(phi), rr * std::sin(phi), z);
    c.positions.push_back((r * d).cast<float>());
    c.normals.push_back(d.cast<float>());
  }
  AddNormalNoise(c, o.noise, o.seed);
  return c;
}

PointCloud SampleHelicoid(double r0, double r1, double pitch, double turns, const SampleOptions& o) {
  PointCloud c;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> j(-o.jitter, o.jitter);
  const double b = pitch / (2 * M_PI);
  const int nu = std::max(2, static_cast<int>(std::round((r1 - r0) / o.spacing)));
  for (int a = 0; a < nu; ++a) {
    const double u = r0 + (r1 - r0) * std::clamp((a + 0.5 + j(rng)) / nu, 0.0, 1.0);
    const double arc = std::sqrt(u * u + b * b) * turns * 2 * M_PI;
    const int nv = std::max(4, static_cast<int>(std::round(arc / o.spacing)));
    for (int k = 0; k < nv; ++k) {
      const double v = turns * 2 * M_PI * (k + 0.5 + j(rng)) / nv;
      const Eigen::Vector3d p(u * std::cos(v), u * std::sin(v), b * v);
      const Eigen::Vector3d pu(std::cos(v), std::sin(v), 0), pv(-u * std::sin(v), u * std::cos(v), b);
      c.positions.push_back(p.cast<float>());
      c.normals.push_back(pu.cross(pv).normalized().cast<float>());
    }
  }
  AddNormalNoise(c, o.noise, o.seed);
  return c;
}

PointCloud SampleRevolution(double r0, double a, double period, double h, const SampleOptions& o) {
  PointCloud c;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> j(-o.jitter, o.jitter);
  const int nz = std::max(2, static_cast<int>(std::round(h / o.spacing)));
  for (int k = 0; k < nz; ++k) {
    const double z = h * std::clamp((k + 0.5 + j(rng)) / nz, 0.0, 1.0);
    const double w = 2 * M_PI / period;
    const double r = r0 * (1 + a * std::sin(w * z)), dr = r0 * a * w * std::cos(w * z);
    const int na = std::max(8, static_cast<int>(std::round(2 * M_PI * r / o.spacing)));
    for (int i = 0; i < na; ++i) {
      const double phi = 2 * M_PI * (i + 0.5 + j(rng)) / na;
      const Eigen::Vector3d radial(std::cos(phi), std::sin(phi), 0);
      c.positions.push_back((r * radial + Eigen::Vector3d(0, 0, z)).cast<float>());
      c.normals.push_back((radial - dr * Eigen::Vector3d::UnitZ()).normalized().cast<float>());
    }
  }
  AddNormalNoise(c, o.noise, o.seed);
  return c;
}

TriangleMesh BoxMesh(const Eigen::Vector3d& s) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(static_cast<float>((i & 1) ? s.x() : 0), static_cast<float>((i & 2) ? s.y() : 0), static_cast<float>((i & 4) ? s.z() : 0));
  const std::uint32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                  {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.push_back({t[0], t[1], t[2]});
  return m;
}

}  // namespace symscan::testing
