#include "engine/symmetry/detect_symmetries.h"

#include "engine/symmetry/detection_state.h"

namespace symscan {

Status SymmetryDetectionOptions::Validate() const {
  SYMSCAN_RETURN_IF_ERROR(segments.Validate());
  SYMSCAN_RETURN_IF_ERROR(inner.Validate());
  SYMSCAN_RETURN_IF_ERROR(validation.Validate());
  SYMSCAN_RETURN_IF_ERROR(candidates.Validate());
  SYMSCAN_RETURN_IF_ERROR(refinement.Validate());
  if (!(relation_tolerance_feat > 0 && relation_tolerance_feat <= 100))
    return InvalidArgumentError("SymmetryDetectionOptions.relation_tolerance_feat must be in (0, 100]");
  if (!(same_rotation_deg > 0 && same_rotation_deg <= 45))
    return InvalidArgumentError("SymmetryDetectionOptions.same_rotation_deg must be in (0, 45]");
  SYMSCAN_RETURN_IF_ERROR(lattice.Validate());
  SYMSCAN_RETURN_IF_ERROR(mirror.Validate());
  SYMSCAN_RETURN_IF_ERROR(completion.Validate());
  SYMSCAN_RETURN_IF_ERROR(gap_closing.Validate());
  SYMSCAN_RETURN_IF_ERROR(verification.Validate());
  SYMSCAN_RETURN_IF_ERROR(CheckRange("max_outer", max_outer, 1, 100000));
  if (min_points < 1) return InvalidArgumentError("min_points must be >= 1, got 0");
  SYMSCAN_RETURN_IF_ERROR(CheckRange("max_failed_rounds", max_failed_rounds, 1, 1000));
  if (search_failed_rounds < 1) return InvalidArgumentError("search_failed_rounds must be >= 1");
  if (!(max_global_fraction > 0 && max_global_fraction <= 1)) return InvalidArgumentError("max_global_fraction must be in (0, 1]");
  return Status::Ok();
}

const char* SymmetrySourceName(SymmetrySource s) {
  switch (s) {
    case SymmetrySource::kSegmentCopies: return "segment_copies";
    case SymmetrySource::kOuterLoop: return "outer_loop";
    case SymmetrySource::kOuterRunnerUp: return "outer_runner_up";
    case SymmetrySource::kLattice: return "lattice";
    case SymmetrySource::kLatticeRunnerUp: return "lattice_runner_up";
    case SymmetrySource::kMirror: return "mirror";
    case SymmetrySource::kDeferredGlobal: return "deferred_global";
  }
  return "unknown";
}

StatusOr<SymmetryDetection> DetectSymmetries(const PointCloud& cloud, const KdTree& tree, const LineFeatures& features,
                                             const SymmetryDetectionOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  SYMSCAN_ASSIGN_OR_RETURN(auto state, DetectionState::Create(cloud, tree, features, options, progress));
  DetectionState& s = *state;
  SYMSCAN_RETURN_IF_ERROR(RunSegmentStage(s));
  SYMSCAN_RETURN_IF_ERROR(RunOuterLoop(s));
  SYMSCAN_RETURN_IF_ERROR(RunLatticeStage(s));
  SYMSCAN_RETURN_IF_ERROR(RunMirrorStage(s));
  SYMSCAN_RETURN_IF_ERROR(KeepDeferredGlobals(s));
  SYMSCAN_RETURN_IF_ERROR(CompleteAllSymmetries(s));
  SYMSCAN_RETURN_IF_ERROR(VerifyAllInstances(s));
  SYMSCAN_RETURN_IF_ERROR(CloseAllInstanceGaps(s));
  OrderByImportance(s.out);
  return std::move(s.out);
}

}  // namespace symscan
