// GenerateFacadeScene: a synthetic building facade sampled like a terrestrial laser scanner,
// with ground truth for symmetry detection (issue 3's facade scene).
//
// The wall (plane y = 0, facing -y; x along the facade, z up) carries:
//  - a grid of recessed windows (reveals, pane, a protruding frame with lintel, a sill);
//  - a second window type on the ground floor (narrower and taller, no sill);
//  - a door (recessed, with a frame) in the middle ground-floor bay;
//  - balconies (a slab with a front parapet) under some upper-floor windows;
//  - a cornice along the top.
// The scanner stands in front of the wall (or several stations along it). Density falls off with range squared and with the
// incidence angle; noise is Gaussian along the ray. Occlusion is real: trees (vertical
// cylinders) between scanner and wall and the facade's own protrusions (frames, sills,
// balconies, cornice) cast shadows, i.e. holes in the scan.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"

namespace symscan::testing {

struct FacadeOptions {
  std::size_t points = 1'000'000;  // exact number of samples
  int floors = 4;
  int windows_per_floor = 6;
  double floor_height = 3.0;       // metres
  double bay_width = 2.5;          // metres per window column
  double window_width = 1.2, window_height = 1.6;
  double recess_depth = 0.25;      // window pane behind the wall plane
  double frame_width = 0.08, frame_depth = 0.06;
  double sill_height = 0.08, sill_depth = 0.15, sill_overhang = 0.1;
  bool second_type = true;         // ground-floor windows of a second type (and a door)
  double balcony_fraction = 0.25;  // of upper-floor windows; [0, 1]
  bool cornice = true;
  int trees = 2;                   // occluding trunks between scanner and wall
  // Scanner stations spread evenly along the facade (a registered multi-station scan; each
  // sample comes from one station, which also decides occlusion). With more than one, the
  // cloud carries no scanner position. >= 1.
  int stations = 1;
  double scanner_distance = 12;    // metres in front of the wall
  double scanner_height = 1.7;
  double noise = 0.003;            // range noise std. dev. (metres)
  std::uint64_t seed = 1;
};

enum class FacadeElementType { kWindow = 0, kGroundWindow = 1, kDoor = 2, kBalconyWindow = 3 };

struct FacadeElement {
  FacadeElementType type = FacadeElementType::kWindow;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // translation from the type's first instance
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();  // bounding box
  int design = 0;  // building design (GenerateStreetScene); offsets are within one design and type
};

struct Trunk {
  double x = 0, y = 0, radius = 0;     // vertical cylinder (infinite height) at (x, y)
};

struct FacadeScene {
  PointCloud cloud;                    // scanner_position set, no normals (a raw scan)
  std::vector<Trunk> trunks;
  std::vector<FacadeElement> elements;
  std::vector<int> label;              // per point: element index, or -1 (wall, cornice)
  std::size_t occluded = 0;            // samples dropped because something blocked the ray
};

FacadeScene GenerateFacadeScene(const FacadeOptions& options);

// GenerateStreetScene: issue 3's city-block scene. `buildings` facades side by side along one
// street (all in the plane y = 0, with 0.5-2 m gaps), cycling through three designs (the
// facade scene's; tall floors with wide bays and large windows; narrow bays, no shops, more
// balconies), each with a seeded number of floors and bays; scanned from `stations` evenly
// spread along the street. Elements carry their design; the same window type in two buildings
// of one design is the same element type (offsets from the design's first instance).
struct StreetOptions {
  std::size_t points = 8'000'000;
  int buildings = 5;
  int min_floors = 3, max_floors = 6;
  int min_bays = 4, max_bays = 8;
  int stations = 6;
  int trees = 5;
  double scanner_distance = 12;
  double scanner_height = 1.7;
  double noise = 0.003;
  std::uint64_t seed = 1;
};
FacadeScene GenerateStreetScene(const StreetOptions& options);
// The cloud only.
PointCloud GenerateFacade(const FacadeOptions& options);

}  // namespace symscan::testing
