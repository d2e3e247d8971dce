#include "tests/eval/scene_families.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace symscan::eval {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

RigidTransform Move(const Vector3d& t) { return RigidTransform::Translation(t); }

RigidTransform Yaw(double a) {
  return RigidTransform::Orthonormalized(Eigen::AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(), Vector3d::Zero());
}

RigidTransform MirrorX() { return RigidTransform::PlaneReflection(Vector3d::UnitX(), 0.0); }

// Part frame (x right, y up, z out of the surface) -> scene frame (z up, surface facing -y).
RigidTransform Upright() {
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  return RigidTransform::Orthonormalized(r, Vector3d::Zero());
}

struct Rng {
  Rng(std::uint64_t seed, std::uint64_t salt) {
    std::seed_seq seq{seed, salt, std::uint64_t{0xe7a1}};
    gen.seed(seq);
  }
  double Uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(gen); }
  int Int(int a, int b) { return std::uniform_int_distribution<int>(a, b)(gen); }
  std::mt19937_64 gen;
};

// Stations around `centre` at `radius` (horizontal), `height` above it, spread over `arc`
// radians around the heading `heading`.
std::vector<Vector3d> StationsOnArc(Rng& rng, const Vector3d& centre, int count, double radius, double height,
                                    double heading, double arc) {
  std::vector<Vector3d> out;
  for (int s = 0; s < count; ++s) {
    const double f = count == 1 ? 0.5 : static_cast<double>(s) / (count - 1);
    const double a = heading + (f - 0.5) * arc + rng.Uniform(-0.1, 0.1);
    const double r = radius * rng.Uniform(0.9, 1.1);
    out.push_back(centre + Vector3d(r * std::cos(a), r * std::sin(a), height * rng.Uniform(0.9, 1.1)));
  }
  return out;
}

// 5 x 7 pixel letters without a mirror symmetry of their own.
const std::vector<std::vector<std::string>>& Letters() {
  static const std::vector<std::vector<std::string>> letters = {
      {"#####", "#....", "#....", "####.", "#....", "#....", "#...."},   // F
      {"#....", "#....", "#....", "#....", "#....", "#....", "#####"},   // L
      {"####.", "#...#", "#...#", "####.", "#....", "#....", "#...."},   // P
      {"####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#"},   // R
      {".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".###."},   // G
      {"..###", "...#.", "...#.", "...#.", "#..#.", "#..#.", ".##.."},   // J
      {"#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#"},   // K
  };
  return letters;
}
const char* kLetterNames = "FLPRGJK";

// Random non-overlapping discs of radius `r` (centres) in a rectangle, away from `taken`.
std::vector<Vector2d> ScatterDiscs(Rng& rng, int count, double r, double x0, double y0, double x1, double y1,
                                   std::vector<std::pair<Vector2d, double>>& taken) {
  std::vector<Vector2d> out;
  for (int tries = 0; tries < 20000 && static_cast<int>(out.size()) < count; ++tries) {
    const Vector2d c(rng.Uniform(x0 + r, x1 - r), rng.Uniform(y0 + r, y1 - r));
    const bool free = std::none_of(taken.begin(), taken.end(),
                                   [&](const auto& t) { return (t.first - c).norm() < t.second + r; });
    if (!free) continue;
    out.push_back(c);
    taken.emplace_back(c, r);
  }
  return out;
}

void BuildLetters(Rng& rng, EvalScene& s) {
  LabelledMesh& m = s.mesh;
  const double w = rng.Uniform(1.9, 2.3), h = rng.Uniform(1.3, 1.6);
  std::vector<std::pair<Vector2d, double>> taken;
  std::vector<Vector3d> holes;
  const double tile = 0.16;
  for (const Vector2d& c : ScatterDiscs(rng, 3, 0.12, -w / 2, -h / 2, w / 2, h / 2, taken)) {
    holes.emplace_back(c.x(), c.y(), rng.Uniform(0.035, 0.055));
  }
  m.AddPlateWithHoles(-w / 2, -h / 2, w / 2, h / 2, 0.02, holes, tile, RigidTransform(), -1);
  const int first = rng.Int(0, 6);
  const int second = (first + rng.Int(1, 6)) % 7;
  const double cell = 0.3 / 7, proud = 0.03;
  const int counts[2] = {6, 5};
  int copy = 0;
  for (int k = 0; k < 2; ++k) {
    const int letter = k == 0 ? first : second;
    const int type = m.AddType(std::string("letter ") + kLetterNames[letter]);
    const auto centres = ScatterDiscs(rng, counts[k], 0.2, -w / 2, -h / 2, w / 2, h / 2, taken);
    for (const Vector2d& c : centres) {
      const bool mirrored = copy++ % 3 == 2;
      RigidTransform place = Move({c.x(), c.y(), 0}) * Yaw(rng.Uniform(-kPi, kPi));
      if (mirrored) place = place * MirrorX();
      place = place * Move({-2.5 * cell, 3.5 * cell, 0});
      const int e = m.AddElement(type, place);
      m.AddPixelGlyph(Letters()[static_cast<std::size_t>(letter)], cell, proud, place, e);
    }
  }
  const int stations = rng.Int(2, 3);
  s.scanner.stations = StationsOnArc(rng, Vector3d::Zero(), stations, 1.1, 1.5, rng.Uniform(-kPi, kPi), 2.2);
  s.scanner.angular_step = 0.0026;
  s.nominal_spacing = 0.0026 * 1.9;
  s.scanner.hole_radius = 0.09;
}

// A window of type A (off-centre mullion, transom on the wide side: no mirror symmetry) or B
// (symmetric: centre mullion, lintel), in facade coordinates with the opening's lower-left
// corner at the origin; the wall is z = 0 and faces +z.
void AddWindow(LabelledMesh& m, bool type_a, double ow, double oh, const RigidTransform& t, int e) {
  const double depth = 0.16;
  m.AddQuad({0, 0, -depth}, {ow, 0, -depth}, {ow, oh, -depth}, {0, oh, -depth}, t, e);  // pane
  m.AddQuad({0, 0, 0}, {0, oh, 0}, {0, oh, -depth}, {0, 0, -depth}, t, e);              // reveals
  m.AddQuad({ow, 0, 0}, {ow, 0, -depth}, {ow, oh, -depth}, {ow, oh, 0}, t, e);
  m.AddQuad({0, 0, 0}, {0, 0, -depth}, {ow, 0, -depth}, {ow, 0, 0}, t, e);
  m.AddQuad({0, oh, 0}, {ow, oh, 0}, {ow, oh, -depth}, {0, oh, -depth}, t, e);
  m.AddBox({-0.08, -0.07, 0}, {ow + 0.08, 0, 0.09}, t, e);  // sill
  if (type_a) {
    const double mx = 0.36 * ow;
    m.AddBox({mx - 0.03, 0, -depth}, {mx + 0.03, oh, -depth + 0.06}, t, e);
    m.AddBox({mx + 0.03, 0.68 * oh - 0.03, -depth}, {ow, 0.68 * oh + 0.03, -depth + 0.06}, t, e);
  } else {
    m.AddBox({ow / 2 - 0.03, 0, -depth}, {ow / 2 + 0.03, oh, -depth + 0.06}, t, e);
    m.AddBox({-0.1, oh + 0.05, 0}, {ow + 0.1, oh + 0.2, 0.06}, t, e);  // lintel
  }
}

void AddDoor(LabelledMesh& m, double ow, double oh, const RigidTransform& t, int e) {
  const double depth = 0.22;
  m.AddQuad({0, 0, -depth}, {ow, 0, -depth}, {ow, oh, -depth}, {0, oh, -depth}, t, e);
  m.AddQuad({0, 0, 0}, {0, oh, 0}, {0, oh, -depth}, {0, 0, -depth}, t, e);
  m.AddQuad({ow, 0, 0}, {ow, 0, -depth}, {ow, oh, -depth}, {ow, oh, 0}, t, e);
  m.AddQuad({0, oh, 0}, {ow, oh, 0}, {ow, oh, -depth}, {0, oh, -depth}, t, e);
  m.AddBox({0.12, 0.15, -depth}, {ow - 0.12, 0.95, -depth + 0.03}, t, e);      // lower panel
  m.AddBox({0.12, 1.15, -depth}, {ow - 0.12, oh - 0.15, -depth + 0.03}, t, e);  // upper panel
  m.AddBox({ow - 0.12, 1.0, -depth}, {ow - 0.06, 1.12, -depth + 0.08}, t, e);   // handle (one side)
}

void AddBalcony(LabelledMesh& m, double bw, const RigidTransform& t, int e) {
  const double depth = 0.8;
  m.AddBox({0, -0.14, 0}, {bw, 0, depth}, t, e);  // slab
  for (int p = 0; p < 5; ++p) {
    const double x = 0.03 + p * (bw - 0.06) / 4;
    m.AddBox({x - 0.02, 0, depth - 0.05}, {x + 0.02, 0.95, depth - 0.01}, t, e);
  }
  m.AddBox({0, 0.95, depth - 0.07}, {bw, 1.0, depth}, t, e);  // hand rail
}

void BuildFacade(Rng& rng, EvalScene& s) {
  LabelledMesh& m = s.mesh;
  const int half = rng.Int(3, 4), floors = rng.Int(3, 4);
  const double bay = rng.Uniform(1.6, 1.9), storey = rng.Uniform(2.9, 3.2), margin = 0.5;
  const double width = 2 * half * bay + 2 * margin, height = floors * storey + 0.6;
  const double aw = rng.Uniform(1.0, 1.2), ah = rng.Uniform(1.3, 1.5), bw = rng.Uniform(0.8, 0.95),
               bh = rng.Uniform(1.5, 1.7), dw = 1.1, dh = 2.3;
  const int type_a = m.AddType("window A"), type_b = m.AddType("window B"), type_door = m.AddType("door"),
            type_balcony = m.AddType("balcony");
  const RigidTransform wall = Upright() * Move({-width / 2, 0, 0});
  const RigidTransform mirror = Move({width, 0, 0}) * MirrorX();  // facade x -> width - x
  const int balcony_bay = rng.Int(0, half - 1);
  std::vector<Eigen::Vector4d> openings;
  for (int f = 0; f < floors; ++f) {
    for (int b = 0; b < 2 * half; ++b) {
      const bool right = b >= half;
      const int local = right ? 2 * half - 1 - b : b;  // bay index within the half, from the edge
      const double bay_x = margin + local * bay;
      const double y = f * storey + 0.9;
      const RigidTransform side = right ? wall * mirror : wall;
      if (f == 0 && local == 1) {
        const double x = bay_x + (bay - dw) / 2;
        openings.push_back(right ? Eigen::Vector4d(width - x - dw, 0, width - x, dh) : Eigen::Vector4d(x, 0, x + dw, dh));
        const RigidTransform t = side * Move({x, 0, 0});
        AddDoor(m, dw, dh, t, m.AddElement(type_door, t));
        continue;
      }
      const bool use_a = f > 0 && !(f == floors - 1 && local == half - 1);
      const double ow = use_a ? aw : bw, oh = use_a ? ah : bh;
      const double x = bay_x + (bay - ow) / 2;
      openings.push_back(right ? Eigen::Vector4d(width - x - ow, y, width - x, y + oh) : Eigen::Vector4d(x, y, x + ow, y + oh));
      const RigidTransform t = side * Move({x, y, 0});
      AddWindow(m, use_a, ow, oh, t, m.AddElement(use_a ? type_a : type_b, t));
      if (f >= 1 && f < floors - 1 && local == balcony_bay) {
        const double bw_balcony = bay - 0.2;
        const RigidTransform tb = side * Move({bay_x + 0.1, y - 0.1, 0});
        AddBalcony(m, bw_balcony, tb, m.AddElement(type_balcony, tb));
      }
    }
  }
  m.AddPanelWithOpenings(0, 0, width, height, openings, wall, -1);
  m.AddBox({-0.1, height, -0.05}, {width + 0.1, height + 0.25, 0.25}, wall, -1);  // cornice
  const int stations = rng.Int(2, 3);
  s.scanner.stations =
      StationsOnArc(rng, Vector3d(0, 0, 0), stations, rng.Uniform(9, 11), 1.7, -kPi / 2, 1.2);
  s.scanner.angular_step = 0.002;
  s.nominal_spacing = 0.002 * 11;
  s.scanner.hole_radius = 0.35;
}

void AddHexBolt(LabelledMesh& m, double across_flats, double height, const RigidTransform& t, int e) {
  std::vector<Vector2d> hex;
  const double r = across_flats / std::sqrt(3.0);
  for (int k = 0; k < 6; ++k) hex.emplace_back(r * std::cos(k * kPi / 3), r * std::sin(k * kPi / 3));
  m.AddCylinder(0.55 * across_flats * 1.25, 0, 0.005, 24, t, e);  // washer
  m.AddConvexPrism(hex, 0.005, 0.005 + height, t, e, true);
}

void AddBracket(LabelledMesh& m, const RigidTransform& t, int e) {
  m.AddBox({0, 0, 0}, {0.18, 0.09, 0.012}, t, e);        // foot
  m.AddBox({0, 0, 0.012}, {0.014, 0.09, 0.14}, t, e);    // upright
  // Gusset on one edge only (no mirror symmetry): a triangle in the xz plane, 1 cm thick.
  const RigidTransform g = t * Move({0.014, 0.0, 0.012}) *
                           RigidTransform::Orthonormalized(Eigen::AngleAxisd(kPi / 2, Vector3d::UnitX()).toRotationMatrix(),
                                                           Vector3d::Zero());
  m.AddConvexPrism({{0, 0}, {0.12, 0}, {0, 0.1}}, -0.01, 0, g, e);
  m.AddCylinder(0.012, 0.012, 0.02, 16, t * Move({0.12, 0.045, 0}), e);  // screw head
}

void BuildMechanical(Rng& rng, EvalScene& s) {
  LabelledMesh& m = s.mesh;
  const double w = rng.Uniform(1.3, 1.5), h = rng.Uniform(0.9, 1.1);
  m.AddBox({-w / 2, -h / 2, -0.03}, {w / 2, h / 2, 0}, RigidTransform(), -1);
  const int type_flange = m.AddType("flange"), type_bolt = m.AddType("hex bolt"), type_bracket = m.AddType("bracket");
  std::vector<std::pair<Vector2d, double>> taken;
  const double flange_r = 0.19, flange_h = 0.04;
  const int bolts = rng.Int(6, 8);
  const double bolt_af = rng.Uniform(0.035, 0.045);
  for (const Vector2d& c : ScatterDiscs(rng, 2, flange_r + 0.02, -w / 2, -h / 2, w / 2, h / 2, taken)) {
    const RigidTransform t = Move({c.x(), c.y(), 0}) * Yaw(rng.Uniform(-kPi, kPi));
    m.AddCylinder(flange_r, 0, flange_h, 64, t, m.AddElement(type_flange, t));
    for (int b = 0; b < bolts; ++b) {
      const double a = 2 * kPi * b / bolts;
      const RigidTransform tb = t * Move({0.135 * std::cos(a), 0.135 * std::sin(a), flange_h}) * Yaw(rng.Uniform(0, kPi / 3));
      AddHexBolt(m, bolt_af, 0.025, tb, m.AddElement(type_bolt, tb));
    }
  }
  int copy = 0;
  for (const Vector2d& c : ScatterDiscs(rng, 4, 0.13, -w / 2, -h / 2, w / 2, h / 2, taken)) {
    RigidTransform t = Move({c.x(), c.y(), 0}) * Yaw(rng.Uniform(-kPi, kPi));
    if (copy++ == 3) t = t * MirrorX();
    t = t * Move({-0.09, -0.045, 0});
    AddBracket(m, t, m.AddElement(type_bracket, t));
  }
  s.scanner.stations = StationsOnArc(rng, Vector3d::Zero(), rng.Int(2, 3), 0.9, 0.9, rng.Uniform(-kPi, kPi), 2.4);
  s.scanner.angular_step = 0.0022;
  s.nominal_spacing = 0.0022 * 1.3;
  s.scanner.hole_radius = 0.06;
}

void AddChair(LabelledMesh& m, const RigidTransform& t, int e) {
  const double leg = 0.035, seat_h = 0.44, sw = 0.44, sd = 0.42;
  for (const Vector2d& c : {Vector2d(0, 0), Vector2d(sw - leg, 0), Vector2d(0, sd - leg), Vector2d(sw - leg, sd - leg)}) {
    m.AddBox({c.x(), c.y(), 0}, {c.x() + leg, c.y() + leg, seat_h}, t, e);
  }
  m.AddBox({-0.01, -0.01, seat_h}, {sw + 0.01, sd + 0.01, seat_h + 0.035}, t, e);
  for (const double x : {0.0, sw - leg}) m.AddBox({x, sd - leg, seat_h + 0.035}, {x + leg, sd, seat_h + 0.5}, t, e);
  for (int k = 0; k < 3; ++k) {
    const double z = seat_h + 0.2 + 0.1 * k;
    m.AddBox({leg, sd - 0.03, z}, {sw - leg, sd - 0.01, z + 0.06}, t, e);
  }
}

void AddStool(LabelledMesh& m, const RigidTransform& t, int e) {
  for (int k = 0; k < 3; ++k) {
    const double a = 2 * kPi * k / 3;
    const Vector2d c(0.11 * std::cos(a), 0.11 * std::sin(a));
    m.AddBox({c.x() - 0.015, c.y() - 0.015, 0}, {c.x() + 0.015, c.y() + 0.015, 0.6}, t, e);
  }
  m.AddCylinder(0.17, 0.6, 0.63, 40, t, e);
  m.AddBox({-0.1, -0.012, 0.25}, {0.1, 0.012, 0.28}, t, e);  // foot rest on one side
}

void AddCrate(LabelledMesh& m, const RigidTransform& t, int e) {
  const double w = 0.32, d = 0.26, h = 0.2, wall = 0.012;
  m.AddBox({0, 0, 0}, {w, d, wall}, t, e);
  m.AddBox({0, 0, wall}, {wall, d, h}, t, e);
  m.AddBox({w - wall, 0, wall}, {w, d, h}, t, e);
  m.AddBox({wall, 0, wall}, {w - wall, wall, h}, t, e);
  m.AddBox({wall, d - wall, wall}, {w - wall, d, h}, t, e);
  m.AddBox({0.2, -0.02, 0.12}, {0.28, 0, 0.15}, t, e);  // label plate, off centre
}

void BuildFurniture(Rng& rng, EvalScene& s) {
  LabelledMesh& m = s.mesh;
  const double w = rng.Uniform(3.6, 4.2), h = rng.Uniform(3.0, 3.4);
  m.AddQuad({-w / 2, -h / 2, 0}, {w / 2, -h / 2, 0}, {w / 2, h / 2, 0}, {-w / 2, h / 2, 0}, RigidTransform(), -1);
  const int type_chair = m.AddType("chair"), type_stool = m.AddType("stool"), type_crate = m.AddType("crate");
  // A shelf along the back (y = h/2): two sides and three boards, background.
  const double shelf_w = 1.6, shelf_d = 0.35, x0 = -shelf_w / 2, y0 = h / 2 - shelf_d - 0.05;
  m.AddBox({x0, y0, 0}, {x0 + 0.02, y0 + shelf_d, 1.4}, RigidTransform(), -1);
  m.AddBox({x0 + shelf_w - 0.02, y0, 0}, {x0 + shelf_w, y0 + shelf_d, 1.4}, RigidTransform(), -1);
  std::vector<std::pair<Vector2d, double>> taken = {{Vector2d(0, y0 + shelf_d / 2), 0.9}};
  for (int k = 0; k < 3; ++k) {
    const double z = 0.05 + 0.45 * k;
    m.AddBox({x0 + 0.02, y0, z}, {x0 + shelf_w - 0.02, y0 + shelf_d, z + 0.02}, RigidTransform(), -1);
    for (int c = 0; c < 2; ++c) {
      if (k == 2 && c == 1) continue;
      const RigidTransform t = Move({x0 + 0.15 + c * 0.7 + rng.Uniform(0, 0.3), y0 + 0.05, z + 0.02});
      AddCrate(m, t, m.AddElement(type_crate, t));
    }
  }
  for (const Vector2d& c : ScatterDiscs(rng, 6, 0.38, -w / 2, -h / 2, w / 2, h / 2, taken)) {
    const RigidTransform t = Move({c.x(), c.y(), 0}) * Yaw(rng.Uniform(-kPi, kPi)) * Move({-0.22, -0.21, 0});
    AddChair(m, t, m.AddElement(type_chair, t));
  }
  for (const Vector2d& c : ScatterDiscs(rng, 4, 0.22, -w / 2, -h / 2, w / 2, h / 2, taken)) {
    const RigidTransform t = Move({c.x(), c.y(), 0}) * Yaw(rng.Uniform(-kPi, kPi));
    AddStool(m, t, m.AddElement(type_stool, t));
  }
  s.scanner.stations = StationsOnArc(rng, Vector3d::Zero(), 3, 2.2, 1.7, rng.Uniform(-kPi, kPi), 3.6);
  s.scanner.angular_step = 0.0035;
  s.nominal_spacing = 0.0035 * 2.6;
  s.scanner.hole_radius = 0.15;
}

void BuildThin(Rng& rng, EvalScene& s) {
  LabelledMesh& m = s.mesh;
  const double length = rng.Uniform(3.2, 4.0), pitch = rng.Uniform(0.11, 0.13), bar = rng.Uniform(0.018, 0.024);
  m.AddQuad({-0.3, -0.35, 0}, {length + 1.7, -0.35, 0}, {length + 1.7, 0.3, 0}, {-0.3, 0.3, 0}, RigidTransform(), -1);
  const int type_baluster = m.AddType("baluster"), type_post = m.AddType("post"), type_slat = m.AddType("slat");
  m.AddBox({0, -0.03, 0.08}, {length, 0.03, 0.12}, RigidTransform(), -1);   // bottom rail
  m.AddBox({0, -0.035, 0.95}, {length, 0.035, 1.0}, RigidTransform(), -1);  // hand rail
  const int per_post = 7;
  const int count = static_cast<int>(length / pitch);
  for (int k = 0; k <= count; ++k) {
    const double x = k * pitch;
    if (k % per_post == 0) {
      const RigidTransform t = Move({x, 0, 0});
      const int e = m.AddElement(type_post, t);
      m.AddBox({-0.035, -0.035, 0}, {0.035, 0.035, 1.05}, t, e);
      m.AddBox({-0.045, -0.045, 1.05}, {0.045, 0.045, 1.08}, t, e);
      m.AddBox({0.035, -0.01, 0.5}, {0.06, 0.01, 0.56}, t, e);  // a bracket on one side
      continue;
    }
    const RigidTransform t = Move({x, 0, 0.12});
    m.AddBox({-bar / 2, -bar / 2, 0}, {bar / 2, bar / 2, 0.83}, t, m.AddElement(type_baluster, t));
  }
  // Blinds beside the railing: slats tilted about their long axis, on two cords (background).
  const double bx = length + 0.4, slat_w = 1.0, tilt = rng.Uniform(0.4, 0.7);
  const int slats = rng.Int(16, 22);
  for (int k = 0; k < slats; ++k) {
    const RigidTransform t =
        Move({bx, 0, 0.3 + 0.045 * k}) *
        RigidTransform::Orthonormalized(Eigen::AngleAxisd(tilt, Vector3d::UnitX()).toRotationMatrix(), Vector3d::Zero());
    m.AddBox({0, -0.025, -0.002}, {slat_w, 0.025, 0.002}, t, m.AddElement(type_slat, t));
  }
  m.AddBox({bx - 0.02, -0.03, 0.3 + 0.045 * slats}, {bx + slat_w + 0.02, 0.03, 0.35 + 0.045 * slats}, RigidTransform(),
           -1);
  s.scanner.stations = StationsOnArc(rng, Vector3d(length / 2 + 0.5, 0, 0), 2, 2.6, 1.3, -kPi / 2, 1.0);
  s.scanner.angular_step = 0.0016;
  s.nominal_spacing = 0.0016 * 2.8;
  s.scanner.hole_radius = 0.08;
}

}  // namespace

const std::vector<std::string>& EvalFamilies() {
  static const std::vector<std::string> families = {"letters", "facade", "mechanical", "furniture", "thin"};
  return families;
}

EvalScene BuildEvalScene(const EvalSceneOptions& options) {
  EvalScene s;
  const auto& families = EvalFamilies();
  const auto it = std::find(families.begin(), families.end(), options.family);
  if (it == families.end()) return s;
  Rng rng(options.seed, static_cast<std::uint64_t>(it - families.begin()));
  if (options.family == "letters") BuildLetters(rng, s);
  if (options.family == "facade") BuildFacade(rng, s);
  if (options.family == "mechanical") BuildMechanical(rng, s);
  if (options.family == "furniture") BuildFurniture(rng, s);
  if (options.family == "thin") BuildThin(rng, s);
  s.scanner.seed = options.seed * 7919 + 17;
  if (options.noisy) {
    s.scanner.range_noise = 0.5 * s.nominal_spacing;
    s.scanner.holes = 6;
  }
  s.name = options.family + "/seed " + std::to_string(options.seed) + (options.noisy ? "/noisy" : "/clean");
  return s;
}

}  // namespace symscan::eval
