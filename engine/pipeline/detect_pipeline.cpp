#include "engine/pipeline/detect_pipeline.h"

#include <chrono>
#include <optional>

#include <spdlog/spdlog.h>

#include "engine/core/threading.h"
#include "engine/pipeline/peak_memory.h"
#include "engine/reconstruction/symmetry_reconstruction.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

namespace {

StatusOr<DetectResult> RunDetectCapped(ScanData input, const DetectOptions& options, Progress& progress) {
  DetectResult r;
  SYMSCAN_ASSIGN_OR_RETURN(r.features, RunFeatures(std::move(input), options.features, progress));
  try {
    auto t0 = std::chrono::steady_clock::now();
    progress.start("symmetry_detection");
    const KdTree tree(r.features.cloud.positions);
    const Bounds b = ComputeBounds(r.features.cloud.positions);
    const LineFeatures view{r.features.lines, r.features.graph, r.features.bases, r.features.epsilon_res.value,
                            r.features.epsilon_feat, b.diagonal(),
                            r.features.exact_lines, r.features.point_part};
    SymmetryDetectionOptions so = options.symmetry;
    so.seed = options.features.seed;
    so.validation.noise = r.features.sampling.noise;
    SYMSCAN_ASSIGN_OR_RETURN(r.detection, DetectSymmetries(r.features.cloud, tree, view, so, progress));
    progress.end();
    r.timings.push_back({"symmetry_detection", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()});
    spdlog::info("detect: {} symmetries, {} relations", r.detection.symmetries.size(), r.detection.relations.size());
    if (options.global_reflections.enabled) {
      t0 = std::chrono::steady_clock::now();
      progress.start("global_reflections");
      GlobalReflectionOptions go = options.global_reflections;
      go.seed = options.features.seed;
      SYMSCAN_ASSIGN_OR_RETURN(r.global_reflections, FindGlobalReflections(r.features.cloud, tree, r.features.epsilon_res.value,
                                                                           r.features.sampling.noise, go, progress));
      SYMSCAN_ASSIGN_OR_RETURN(r.detection.funnel.snapped_reflections,
                               SnapToGlobalReflections(r.features.cloud, r.features.epsilon_res.value,
                                                       r.features.sampling.noise, r.global_reflections,
                                                       options.reflection_snap, r.detection));
      progress.end();
      r.timings.push_back({"global_reflections", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()});
      spdlog::info("detect: {} global mirror planes, {} mirrored instances snapped onto them",
                   r.global_reflections.planes.size(), r.detection.funnel.snapped_reflections);
    }
    if (options.reconstruct) {
      t0 = std::chrono::steady_clock::now();
      progress.start("reconstruction");
      SYMSCAN_ASSIGN_OR_RETURN(PointCloud rec, ReconstructBySymmetry(r.features.cloud, r.detection, r.features.epsilon_res.value, {}, progress));
      r.reconstructed = std::move(rec);
      progress.end();
      r.timings.push_back({"reconstruction", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()});
    }
  } catch (const std::bad_alloc&) {
    return ResourceExhaustedError("RunDetect: out of memory");
  } catch (const std::exception& e) {
    return InternalError(std::string("RunDetect: ") + e.what());
  }
  r.peak_memory_mb = PeakMemoryMb();
  return r;
}

}  // namespace

StatusOr<DetectResult> RunDetect(ScanData input, const DetectOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  std::optional<StatusOr<DetectResult>> out;
  ThreadLimit(options.features.threads).Run([&] { out.emplace(RunDetectCapped(std::move(input), options, progress)); });
  return std::move(*out);
}

}  // namespace symscan
