// ExtractMeshFeatureLines: feature lines of an exact triangle mesh (thesis 5.2.1): crease
// edges (the two faces have different planes), border edges (one face) and, optionally,
// triangle-triangle intersections. Collinear feature edges are merged across the
// triangulation into straight runs, and each run is sampled every `spacing`, so the output
// does not depend on how the surface was triangulated.
#pragma once

#include <vector>

#include "engine/analysis/line_sample.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"

namespace symscan {

struct MeshFeatureLineOptions {
  double crease_angle_deg = 10;    // dihedral angle above which an edge is a crease; (0, 180)
  double spacing = 0;              // sample spacing along the lines (input units); > 0
  double merge_angle_deg = 1;      // edges this close in direction merge into one run; (0, 30)
  bool intersections = true;       // add triangle-triangle intersection segments
  Status Validate() const;
};

struct MeshFeatureLineResult {
  std::vector<LineSample> samples;
  std::size_t crease_edges = 0;
  std::size_t border_edges = 0;
  std::size_t intersection_segments = 0;
  std::size_t runs = 0;            // merged straight runs
};

StatusOr<MeshFeatureLineResult> ExtractMeshFeatureLines(const TriangleMesh& mesh, const MeshFeatureLineOptions& options,
                                                        Progress& progress = NullProgress());

}  // namespace symscan
