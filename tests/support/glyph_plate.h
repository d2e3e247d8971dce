// GenerateGlyphPlate: the thesis' Figure 4.8 scene with a known answer: a flat plate carrying
// raised glyphs ("F" and "L" shapes made of boxes, neither mirror-symmetric) at random
// rotations about z and translations, some mirrored. Every copy's rigid transform (glyph frame
// -> plate frame, reflections included) and every point's glyph label are returned.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/core/rigid_transform.h"

namespace symscan::testing {

struct GlyphPlateOptions {
  int copies_per_type = 4;     // glyph copies of each of the two types
  int mirrored_per_type = 1;   // of which this many are mirror images
  double spacing = 0.01;       // sample spacing (m)
  double noise = 0;            // std. dev. along the normal
  double glyph_size = 0.6;     // glyph height (m); width 2/3 of it; strokes are 1/6 of it
  double height = 0.1;         // how far glyphs stand up from the plate
  std::uint64_t seed = 1;
};

struct GlyphInstance {
  int type = 0;                 // 0 = F, 1 = L
  RigidTransform transform;     // glyph frame -> plate frame
};

struct GlyphPlate {
  PointCloud cloud;                   // with exact normals
  std::vector<GlyphInstance> instances;
  std::vector<int> label;             // per point: instance index, or -1 for the plate
};

GlyphPlate GenerateGlyphPlate(const GlyphPlateOptions& options);

}  // namespace symscan::testing
