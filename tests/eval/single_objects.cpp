#include "tests/eval/single_objects.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Geometry>

namespace symscan::eval {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

RigidTransform Move(const Vector3d& t) { return RigidTransform::Translation(t); }
RigidTransform Rotate(double angle, const Vector3d& axis, const Vector3d& at = Vector3d::Zero()) {
  return Move(at) * RigidTransform::Orthonormalized(Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(), Vector3d::Zero());
}

// A vertical plane through the z axis containing the direction at `angle` (radians from x).
TruePlane RadialPlane(double angle) { return {Vector3d(-std::sin(angle), std::cos(angle), 0), 0}; }

void Chair(SingleObject& s) {
  LabelledMesh& m = s.mesh;
  const RigidTransform id;
  m.AddBox({-0.22, -0.2, 0.43}, {0.22, 0.2, 0.47}, id, -1);
  for (double x : {-0.19, 0.15})
    for (double y : {-0.17, 0.13}) m.AddBox({x, y, 0}, {x + 0.04, y + 0.04, 0.43}, id, -1);
  m.AddBox({-0.22, 0.16, 0.47}, {0.22, 0.2, 0.9}, id, -1);
  m.AddBox({-0.17, 0.14, 0.6}, {0.17, 0.16, 0.66}, id, -1);  // a lumbar bar in front of the back
  s.planes = {{Vector3d::UnitX(), 0}};
}

void Table(SingleObject& s) {
  LabelledMesh& m = s.mesh;
  const RigidTransform id;
  m.AddBox({-0.6, -0.35, 0.72}, {0.6, 0.35, 0.75}, id, -1);
  for (double x : {-0.575, 0.525})
    for (double y : {-0.325, 0.275}) m.AddBox({x, y, 0}, {x + 0.05, y + 0.05, 0.72}, id, -1);
  s.planes = {{Vector3d::UnitX(), 0}, {Vector3d::UnitY(), 0}};
}

void Mug(SingleObject& s) {
  LabelledMesh& m = s.mesh;
  m.AddCylinder(0.04, 0, 0.1, 48, RigidTransform(), -1);
  // The handle: a half ring of 12 boxes in the xz plane on the +x side, above the body's middle
  // (so the plane z = 0.05 is no mirror).
  const Vector3d centre(0.04, 0, 0.062);
  for (int i = 0; i < 12; ++i) {
    const double a = -kPi / 2 + (i + 0.5) * kPi / 12;
    const Vector3d at = centre + 0.03 * Vector3d(std::cos(a), 0, std::sin(a));
    m.AddBox({-0.005, -0.006, -0.0045}, {0.005, 0.006, 0.0045}, Move(at) * Rotate(-a, Vector3d::UnitY()), -1);
  }
  s.planes = {{Vector3d::UnitY(), 0}};
}

void Stool(SingleObject& s) {
  LabelledMesh& m = s.mesh;
  m.AddCylinder(0.18, 0.45, 0.48, 48, RigidTransform(), -1);
  for (double deg : {90.0, 210.0, 330.0}) {
    const double a = deg * kPi / 180;
    m.AddCylinder(0.015, 0, 0.45, 12, Move({0.13 * std::cos(a), 0.13 * std::sin(a), 0}), -1);
    s.planes.push_back(RadialPlane(a));
  }
}

void Vase(SingleObject& s) {
  LabelledMesh& m = s.mesh;
  const int sides = 96, rings = 30;
  const auto radius = [](double z) { return 0.07 + 0.035 * std::sin(kPi * z / 0.3 * 1.5) * (1 - z / 0.45); };
  const auto at = [&](int k, int j) {
    const double z = 0.3 * j / rings, a = 2 * kPi * k / sides;
    return Vector3d(radius(z) * std::cos(a), radius(z) * std::sin(a), z);
  };
  const RigidTransform id;
  for (int j = 0; j < rings; ++j)
    for (int k = 0; k < sides; ++k) m.AddQuad(at(k, j), at(k + 1, j), at(k + 1, j + 1), at(k, j + 1), id, -1);
  for (int k = 0; k < sides; ++k) m.AddTriangle(Vector3d::Zero(), at(k + 1, 0), at(k, 0), id, -1);
  s.axial = true;
  s.axis_point = Vector3d::Zero();
  s.axis_direction = Vector3d::UnitZ();
}

void Bracket(SingleObject& s) {
  LabelledMesh& m = s.mesh;
  const RigidTransform id;
  m.AddBox({-0.1, 0, 0}, {0.1, 0.08, 0.01}, id, -1);     // base
  m.AddBox({-0.1, 0, 0.01}, {0.1, 0.01, 0.08}, id, -1);  // upright
  // Gussets: triangles in the yz plane, extruded along x (local x -> y, y -> z, z -> x).
  Eigen::Matrix3d r;
  r << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  const RigidTransform yz = RigidTransform::Orthonormalized(r, Vector3d::Zero());
  for (double x : {-0.075, 0.065})
    m.AddConvexPrism({{0.01, 0.01}, {0.06, 0.01}, {0.01, 0.06}}, x, x + 0.01, yz, -1);
  for (double x : {-0.05, 0.05}) m.AddCylinder(0.012, 0.01, 0.016, 24, Move({x, 0.055, 0}), -1);
  s.planes = {{Vector3d::UnitX(), 0}};
}

RigidTransform RandomPose(std::mt19937_64& gen) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(gen), n(gen), n(gen), n(gen));
  q.normalize();
  std::uniform_real_distribution<double> u(-1, 1);
  return RigidTransform::Orthonormalized(q.toRotationMatrix(), Vector3d(u(gen), u(gen), u(gen)));
}

}  // namespace

const std::vector<std::string>& SingleObjectNames() {
  static const std::vector<std::string> names = {"chair", "table", "mug", "stool", "vase", "bracket"};
  return names;
}

SingleObject BuildSingleObject(const SingleObjectOptions& options) {
  SingleObject s;
  if (options.object == "chair") Chair(s);
  else if (options.object == "table") Table(s);
  else if (options.object == "mug") Mug(s);
  else if (options.object == "stool") Stool(s);
  else if (options.object == "vase") Vase(s);
  else if (options.object == "bracket") Bracket(s);
  else return s;
  s.name = options.object + "/pose " + std::to_string(options.pose_seed) + (options.noisy ? "/noisy" : "/clean");
  std::seed_seq seq{options.pose_seed, std::uint64_t{0x5e1f}};
  std::mt19937_64 gen(seq);
  const RigidTransform pose = RandomPose(gen);
  for (auto& v : s.mesh.mesh.vertices) v = pose.Apply(v.cast<double>()).cast<float>();
  for (TruePlane& p : s.planes) {
    p.normal = pose.ApplyToVector(p.normal);
    p.offset += p.normal.dot(pose.translation());
  }
  s.axis_point = pose.Apply(s.axis_point);
  s.axis_direction = pose.ApplyToVector(s.axis_direction);
  Vector3d lo = Vector3d::Constant(1e30), hi = Vector3d::Constant(-1e30);
  for (const auto& v : s.mesh.mesh.vertices) lo = lo.cwiseMin(v.cast<double>()), hi = hi.cwiseMax(v.cast<double>());
  s.diagonal = (hi - lo).norm();
  const Vector3d centre = 0.5 * (lo + hi);
  // Three stations around the object and above it, in the object's own upright frame (a
  // scanner stands on the floor the object stands on).
  const Vector3d up = pose.ApplyToVector(Vector3d::UnitZ());
  const Vector3d side = pose.ApplyToVector(Vector3d::UnitX());
  const Vector3d other = up.cross(side);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  const double range = 3 * s.diagonal;
  for (int k = 0; k < 3; ++k) {
    const double a = 2 * kPi * k / 3 + 0.4 + jitter(gen);
    s.scanner.stations.push_back(centre + range * (std::cos(a) * side + std::sin(a) * other) + (0.8 + jitter(gen)) * range * up);
  }
  s.scanner.angular_step = 1.0 / 900.0;  // about diagonal / 300 at the stations' range
  s.scanner.range_noise = options.noisy ? 0.002 * s.diagonal : 0;
  s.scanner.dropout = 0.02;
  s.scanner.seed = options.pose_seed * 31 + (options.noisy ? 1 : 0);
  return s;
}

}  // namespace symscan::eval
