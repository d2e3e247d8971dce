#include "engine/visualize/render_points.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace symscan {

Status RenderOptions::Validate() const {
  if (width < 16 || width > 16384) return InvalidArgumentError("RenderOptions.width must be in [16, 16384]");
  return Status::Ok();
}

std::array<std::uint8_t, 3> LabelColor(long long i) {
  if (i < 0) return {150, 150, 150};
  const double h = std::fmod(0.13 + 0.618033988749895 * static_cast<double>(i), 1.0) * 6.0;
  const double s = 0.85, v = 0.95;
  const int k = static_cast<int>(h);
  const double f = h - k, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = v, g = t, b = p;
  switch (k % 6) {
    case 0: r = v, g = t, b = p; break;
    case 1: r = q, g = v, b = p; break;
    case 2: r = p, g = v, b = t; break;
    case 3: r = p, g = q, b = v; break;
    case 4: r = t, g = p, b = v; break;
    default: r = v, g = p, b = q; break;
  }
  return {static_cast<std::uint8_t>(r * 255), static_cast<std::uint8_t>(g * 255), static_cast<std::uint8_t>(b * 255)};
}

StatusOr<Image> RenderPoints(const std::vector<RenderLayer>& layers, const RenderOptions& options) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  // View basis: right, up, toward viewer.
  Eigen::Vector3f right(1, 0, 0), up(0, 0, 1);
  switch (options.view) {
    case RenderView::kFront: right = {1, 0, 0}, up = {0, 0, 1}; break;   // looking along +y
    case RenderView::kBack: right = {-1, 0, 0}, up = {0, 0, 1}; break;
    case RenderView::kTop: right = {1, 0, 0}, up = {0, 1, 0}; break;     // looking along -z
    case RenderView::kSide: right = {0, 1, 0}, up = {0, 0, 1}; break;    // looking along -x
    case RenderView::kIso: right = Eigen::Vector3f(1, 1, 0).normalized(), up = Eigen::Vector3f(-1, 1, 2).normalized(); break;
  }
  const Eigen::Vector3f toward = right.cross(up);
  float x0 = 1e30f, x1 = -1e30f, y0 = 1e30f, y1 = -1e30f;
  std::size_t total = 0;
  for (const auto& l : layers)
    for (const auto& p : l.positions) {
      if (!p.allFinite()) continue;
      const float x = p.dot(right), y = p.dot(up);
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      ++total;
    }
  if (total == 0) return FailedPreconditionError("RenderPoints: nothing to render");
  float z0 = 1e30f, z1 = -1e30f;
  for (const auto& l : layers)
    for (const auto& p : l.positions)
      if (p.allFinite()) z0 = std::min(z0, p.dot(toward)), z1 = std::max(z1, p.dot(toward));
  const float span_z = std::max(z1 - z0, 1e-9f);
  const float span_x = std::max(x1 - x0, 1e-9f), span_y = std::max(y1 - y0, 1e-9f);
  const int margin = 8;
  Image img;
  img.width = options.width;
  constexpr int kMaxHeight = 16384;
  // Scaled to the width unless the height would exceed kMaxHeight (a wall seen edge-on has
  // span_x ~ 0): then to that height, so every point stays inside the image.
  const float scale = std::min(static_cast<float>(options.width - 2 * margin) / span_x,
                               static_cast<float>(kMaxHeight - 2 * margin) / span_y);
  img.height = std::clamp(static_cast<int>(span_y * scale) + 2 * margin, 16, kMaxHeight);
  img.rgb.assign(static_cast<std::size_t>(img.width) * img.height * 3, 255);
  std::vector<float> depth(static_cast<std::size_t>(img.width) * img.height, -std::numeric_limits<float>::infinity());
  const Eigen::Vector3f light = (toward + 0.3f * up + 0.2f * right).normalized();
  for (const auto& l : layers) {
    const bool per_point = l.colors.size() == l.positions.size();
    const bool shade = l.normals.size() == l.positions.size();
    for (std::size_t i = 0; i < l.positions.size(); ++i) {
      const Eigen::Vector3f& p = l.positions[i];
      if (!p.allFinite()) continue;
      const int cx = margin + static_cast<int>((p.dot(right) - x0) * scale);
      const int cy = img.height - 1 - margin - static_cast<int>((p.dot(up) - y0) * scale);
      const float z = l.on_top ? std::numeric_limits<float>::max() : p.dot(toward);
      std::array<std::uint8_t, 3> c = per_point ? l.colors[i] : (l.colors.empty() ? std::array<std::uint8_t, 3>{60, 60, 60} : l.colors[0]);
      if (shade) {
        const float s = 0.35f + 0.65f * std::fabs(l.normals[i].dot(light));
        for (auto& ch : c) ch = static_cast<std::uint8_t>(std::min(255.0f, ch * s));
      } else if (!l.on_top) {
        // No normals: depth cue, nearer points brighter.
        const float s = 0.45f + 0.55f * (p.dot(toward) - z0) / span_z;
        for (auto& ch : c) ch = static_cast<std::uint8_t>(std::min(255.0f, ch * s));
      }
      const int r = l.splat_radius_px;
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          if (dx * dx + dy * dy > r * r) continue;
          const int x = cx + dx, y = cy + dy;
          if (x < 0 || y < 0 || x >= img.width || y >= img.height) continue;
          const std::size_t k = static_cast<std::size_t>(y) * img.width + x;
          if (z < depth[k]) continue;
          depth[k] = z;
          std::copy(c.begin(), c.end(), img.rgb.begin() + static_cast<std::ptrdiff_t>(3 * k));
        }
    }
  }
  return img;
}

}  // namespace symscan
