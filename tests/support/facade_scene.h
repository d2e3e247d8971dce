// GenerateFacade: a synthetic building facade sampled like a terrestrial laser scanner, for
// benchmarks and (later) symmetry ground truth. A wall with a grid of recessed windows, each
// with a protruding frame and a sill; the scanner stands in front of the wall. Density falls
// off with range squared and with the incidence angle; noise is Gaussian along the ray.
#pragma once

#include <cstdint>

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
  double scanner_distance = 12;    // metres in front of the wall
  double scanner_height = 1.7;
  double noise = 0.003;            // range noise std. dev. (metres)
  std::uint64_t seed = 1;
};

// The cloud has `scanner_position` set and no normals (as a raw scan).
PointCloud GenerateFacade(const FacadeOptions& options);

}  // namespace symscan::testing
