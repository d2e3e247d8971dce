// RenderPoints: orthographic splat rendering of point layers with a depth buffer, for
// looking at results without a GUI (symscan render). Later layers draw on top when
// `on_top` is set (feature lines over the scan).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/core/status.h"

namespace symscan {

struct RenderLayer {
  std::vector<Eigen::Vector3f> positions;
  std::vector<std::array<std::uint8_t, 3>> colors;  // one per point, or one for all
  std::vector<Eigen::Vector3f> normals;             // optional, for Lambert shading
  int splat_radius_px = 1;
  bool on_top = false;                               // ignore depth against earlier layers
};

enum class RenderView { kFront, kBack, kTop, kSide, kIso };

struct RenderOptions {
  int width = 1600;  // pixels; height follows the aspect of the projected bounds, up to 16384 (a
                     // taller scene is scaled down to fit it)
  RenderView view = RenderView::kFront;
  Status Validate() const;
};

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};

StatusOr<Image> RenderPoints(const std::vector<RenderLayer>& layers, const RenderOptions& options);

// A distinct colour for label `i` (golden-ratio hue walk); -1 gives grey.
std::array<std::uint8_t, 3> LabelColor(long long i);

}  // namespace symscan
