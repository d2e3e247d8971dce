// GenerateGlyphPlate: the thesis' Figure 4.8 scene with a known answer: a flat plate carrying
// raised glyphs at random rotations about z and translations, some mirrored, some cut by a
// hole. A glyph is a prism over an irregular polygon (random corner angles and edge lengths,
// so it has no repeated sub-part and no mirror symmetry of its own); two glyph types. Every
// copy's rigid transform (glyph frame -> plate frame, reflections included) and every
// point's glyph label are returned.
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
  double glyph_size = 1.0;     // glyph diameter (m)
  double height = 0.12;        // how far glyphs stand up from the plate
  int holes = 1;               // copies (of type 0) with a hole cut into them
  std::uint64_t seed = 1;
};

struct GlyphInstance {
  int type = 0;                 // glyph type, 0 or 1
  bool has_hole = false;
  RigidTransform transform;     // glyph frame -> plate frame
};

struct GlyphPlate {
  PointCloud cloud;                   // with exact normals
  std::vector<GlyphInstance> instances;
  std::vector<int> label;             // per point: instance index, or -1 for the plate
};

GlyphPlate GenerateGlyphPlate(const GlyphPlateOptions& options);

}  // namespace symscan::testing
