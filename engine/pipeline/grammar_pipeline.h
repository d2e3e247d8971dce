// RunGrammar: `symscan grammar` in-process (thesis chapter 5): the partial symmetries of a mesh
// (chapter 4, RunDetect on exact mesh lines) give the candidate transformations: every map
// T_j T_i^-1 between two instances of a verified symmetry, and every verified relation. The
// mesh goes on a voxel grid of side eps_s = r / voxels_per_r (MeshVoxelGeometry), and
// ExtractGrammar reads the docking sites, dockers, rules and 1-grids off the r-symmetries.
//
// Inputs are meshes (OBJ, PLY with faces, OFF, STL); a point cloud is refused with
// FAILED_PRECONDITION (the point-based comparison of scans is not part of this stage yet).
// Frames: everything is in the mesh's own frame (vertices relative to mesh.origin).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"
#include "engine/grammar/extract_grammar.h"
#include "engine/grammar/mesh_voxel_geometry.h"
#include "engine/io/scan_data.h"
#include "engine/pipeline/detect_pipeline.h"

namespace symscan {

struct GrammarJobOptions {
  DetectOptions detect = {};          // the candidate transformations (chapter 4)
  // Similarity radius r (mesh units), thesis 5.1.1; unset = 1.6 % of the longest side of the
  // bounding box (thesis 5.3.5). > 0 when set.
  std::optional<double> r;
  double voxels_per_r = 4;            // eps_s = r / voxels_per_r (thesis 5.2: 4); [1, 16]
  std::size_t max_candidates = 512;   // instance maps and relations kept, most important symmetry first; >= 1
  GrammarOptions grammar = {};        // symmetry.r is set from r
  MeshVoxelOptions voxels = {};       // voxel_size is set from eps_s
  // INVALID_ARGUMENT naming the setting: r > 0 and finite, voxels_per_r, max_candidates,
  // then detect.Validate() and grammar's and voxels' own checks.
  Status Validate() const;
};

struct GrammarRunResult {
  TriangleMesh mesh;                  // the input mesh (its frame is the grammar's)
  std::optional<MeshVoxelGeometry> geometry;  // the mesh on the grid; voxel ids of the grammar index it
  bool r_given = false;               // r came from the options, not the default
  double r = 0;
  double epsilon_s = 0;
  MeshVoxelStats voxels;
  std::size_t detected_symmetries = 0;
  std::size_t candidates = 0;         // candidate transformations handed to ExtractGrammar
  ShapeGrammar grammar;
  std::vector<StageTiming> timings;   // detection, voxel_geometry, grammar
  double peak_memory_mb = 0;
};

StatusOr<GrammarRunResult> RunGrammar(ScanData input, const GrammarJobOptions& options,
                                      Progress& progress = NullProgress());

// The candidates of a detection: T_j T_i^-1 for every pair of instances of each symmetry (most
// important symmetry first), then the relations, at most `max_count`.
std::vector<RigidTransform> CandidateTransformations(const SymmetryDetection& detection, std::size_t max_count);

}  // namespace symscan
