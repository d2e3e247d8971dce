#include "engine/pipeline/grammar_pipeline.h"

#include <chrono>
#include <cmath>

#include <spdlog/spdlog.h>

#include "engine/core/threading.h"
#include "engine/pipeline/peak_memory.h"

namespace symscan {

Status GrammarJobOptions::Validate() const {
  if (r && (!std::isfinite(*r) || !(*r > 0)))
    return InvalidArgumentError("r must be finite and > 0, got " + std::to_string(*r));
  SYMSCAN_RETURN_IF_ERROR(CheckRange("voxels_per_r", voxels_per_r, 1, 16));
  if (max_candidates < 1) return InvalidArgumentError("max_candidates must be >= 1");
  SYMSCAN_RETURN_IF_ERROR(detect.Validate());
  // r and eps_s are filled in per input; check the rest with placeholders.
  GrammarOptions g = grammar;
  g.symmetry.r = 1;
  SYMSCAN_RETURN_IF_ERROR(g.Validate());
  MeshVoxelOptions v = voxels;
  v.voxel_size = 1;
  return v.Validate();
}

std::vector<RigidTransform> CandidateTransformations(const SymmetryDetection& detection, std::size_t max_count) {
  std::vector<RigidTransform> out;
  for (const DetectedSymmetry& s : detection.symmetries)
    for (std::size_t i = 0; i < s.instances.size(); ++i)
      for (std::size_t j = 0; j < s.instances.size(); ++j) {
        if (i == j) continue;
        if (out.size() >= max_count) return out;
        out.push_back(s.instances[j] * s.instances[i].Inverse());
      }
  for (const SymmetryRelation& rel : detection.relations) {
    if (out.size() >= max_count) return out;
    out.push_back(rel.transform);
  }
  return out;
}

namespace {

double SecondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

namespace {

StatusOr<GrammarRunResult> RunGrammarCapped(ScanData input, const GrammarJobOptions& options, Progress& progress) {
  if (!input.mesh || input.mesh->faces.empty())
    return FailedPreconditionError("RunGrammar: the input (" + input.format + ") " +
                                   (input.mesh ? "is a mesh without faces" : "is a point cloud") +
                                   "; grammar extraction needs a triangle mesh (OBJ, PLY with faces, OFF, STL)");
  GrammarRunResult out;
  out.mesh = *input.mesh;
  out.r_given = options.r.has_value();
  out.r = options.r ? *options.r : DefaultSimilarityRadius(out.mesh);
  if (!(out.r > 0))
    return FailedPreconditionError("RunGrammar: the mesh's bounding box is a point; no similarity radius");
  out.epsilon_s = out.r / options.voxels_per_r;

  auto t = std::chrono::steady_clock::now();
  progress.start("grammar_detection");
  // The rules apply the candidate maps to the mesh and must stay r-similar: a mesh piece's map
  // comes from aligning its samples (accurate to a fraction of eps_res, not to the mesh), and one
  // replacement with such a map left a box wall's variant r-similar on 998 of 999 samples. The
  // grammar's detection runs the segment stage without the mesh's pieces, and without cutting
  // segments at concave creases (the parts' maps are aligned on samples the same way).
  DetectOptions detect = options.detect;
  detect.symmetry.segments.split_mesh_parts = false;
  detect.symmetry.segments.split_concave = false;
  SYMSCAN_ASSIGN_OR_RETURN(DetectResult detected, RunDetect(std::move(input), detect, progress));
  out.timings.push_back({"detection", SecondsSince(t)});
  out.detected_symmetries = detected.detection.symmetries.size();
  const std::vector<RigidTransform> candidates = CandidateTransformations(detected.detection, options.max_candidates);
  out.candidates = candidates.size();
  spdlog::info("grammar: {} symmetries, {} candidate transformations; r = {:.6g}, eps_s = {:.6g}",
               out.detected_symmetries, out.candidates, out.r, out.epsilon_s);

  t = std::chrono::steady_clock::now();
  progress.start("voxel_geometry");
  MeshVoxelOptions vo = options.voxels;
  vo.voxel_size = out.epsilon_s;
  SYMSCAN_ASSIGN_OR_RETURN(out.geometry, MeshVoxelGeometry::Build(out.mesh, vo, progress));
  const MeshVoxelGeometry& geometry = *out.geometry;
  out.voxels = geometry.stats();
  out.timings.push_back({"voxel_geometry", SecondsSince(t)});
  spdlog::info("grammar: {} voxels, {} triangles ({} zero-area or sliver left out), {} feature edges",
               out.voxels.voxels, out.voxels.triangles, out.voxels.degenerate, out.voxels.feature_edges);

  t = std::chrono::steady_clock::now();
  progress.start("grammar");
  GrammarOptions go = options.grammar;
  go.symmetry.r = out.r;
  SYMSCAN_ASSIGN_OR_RETURN(out.grammar, ExtractGrammar(geometry, candidates, go, progress));
  out.timings.push_back({"grammar", SecondsSince(t)});
  progress.end();
  spdlog::info("grammar: {} docking sites, {} non-terminals, {} rules, {} grids{}", out.grammar.sites.size(),
               out.grammar.nonterminals.size(), out.grammar.rules.size(), out.grammar.grids.size(),
               out.grammar.empty_reason.empty() ? "" : " (" + out.grammar.empty_reason + ")");
  out.peak_memory_mb = PeakMemoryMb();
  return out;
}

}  // namespace

StatusOr<GrammarRunResult> RunGrammar(ScanData input, const GrammarJobOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  std::optional<StatusOr<GrammarRunResult>> out;
  ThreadLimit(options.detect.features.threads).Run([&] { out.emplace(RunGrammarCapped(std::move(input), options, progress)); });
  return std::move(*out);
}

}  // namespace symscan
