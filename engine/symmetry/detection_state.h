// DetectionState: what DetectSymmetries' stages share while they grow the decomposition
// (thesis 4.5 and the searches beyond it). Internal to engine/symmetry: the stages read the
// inputs and options through it and record every symmetry they keep through Record(), so the
// labels, relations, lattice steps and completion maps stay consistent between stages.
//
// Not thread-safe: the stages run one after another (each stage is parallel inside).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "engine/symmetry/detect_symmetries.h"

namespace symscan {

// Salts that give each randomized stage its own stream from the one --seed.
constexpr std::uint64_t kValidationIndexSalt = 17;  // the plane-fit subset
constexpr std::uint64_t kRoundSeedFactor = 7919;    // outer round r: seed x 7919 + r
constexpr std::uint64_t kLatticeSalt = 104729;      // lattice search r: seed x 7919 + 104729 + r
constexpr std::uint64_t kMirrorSeedFactor = 31;     // mirror search r: seed x 31 + r

struct DetectionState {
  // Builds the shared matcher and validation index. `cloud`, `tree`, `features`, `options`
  // and `progress` must outlive the state.
  static StatusOr<std::unique_ptr<DetectionState>> Create(const PointCloud& cloud, const KdTree& tree,
                                                          const LineFeatures& features,
                                                          const SymmetryDetectionOptions& options, Progress& progress);
  DetectionState(const DetectionState&) = delete;
  DetectionState& operator=(const DetectionState&) = delete;

  // Inputs.
  const PointCloud& cloud;
  const KdTree& tree;
  const LineFeatures& features;
  const SymmetryDetectionOptions& options;
  Progress& progress;
  // Options derived from `options` (the seed and min_points passed down); the matcher keeps a
  // reference to `inner`.
  const InnerLoopOptions inner;
  const CandidateLoopOptions candidates;
  const RefinementOptions refinement;
  const LineMatcher matcher;
  std::unique_ptr<ValidationIndex> index;
  const Eigen::Vector3d centre;  // of the scan's bounding box
  const double same_map;         // relation_tolerance_feat x eps_feat, scan units
  const double same_angle;       // same_rotation_deg, radians
  const double voxel;            // validation voxel: voxel_size_res x eps_res

  // What the stages have found so far.
  SymmetryDetection out;
  std::vector<char> usable;  // per base: 1 = not visited, 2 = a target only (never drawn as B0), 0 = visited
  std::vector<SymmetryCandidate> deferred;               // global symmetries, revisited at the end
  std::vector<std::pair<RigidTransform, int>> lattice;   // steps between kept instances, counted
  std::vector<std::pair<RigidTransform, int>> instance_relations;  // maps for completion, counted
  std::vector<char> on_support;  // per scan point, from the segment stage (empty when it did not run)

  // The relations of candidate `c` (its verified instance transforms) join `out.relations`,
  // merged with a known one within same_map / same_angle. `raise_support`: whether a known
  // relation takes the candidate's support when higher.
  void AddRelations(const SymmetryCandidate& c, int symmetry, bool raise_support = true);
  // Whether a symmetry is a 2-instance one covering more than max_global_fraction of the scan.
  bool IsGlobal(const ValidatedSymmetry& v) const;
  // Labels `c`'s points as symmetry `id` and appends it to out.symmetries.
  void Keep(const SymmetryCandidate& c, const RefinementStats& stats, int id, SymmetrySource source);
  // Keep(), then its lattice steps and instance relations are collected and, on a lattice, it
  // is completed at once (SymmetryDetectionOptions::early_completion).
  Status Record(const SymmetryCandidate& c, const RefinementStats& stats, int id, SymmetrySource source);
  // The kLatticeSteps most common steps, most common first.
  std::vector<RigidTransform> TopSteps() const;
  // The maps completion tries now (CompletionMaps over the instance relations, most seen first).
  std::vector<RigidTransform> CompletionMapsNow();
  // Bases whose corner lies on claimed geometry are visited (usable 0).
  void VisitClaimedBases();
  // Completes symmetry `id` under `maps` (CompleteInstances).
  Status Complete(std::size_t id, const std::vector<RigidTransform>& maps);

 private:
  DetectionState(const PointCloud& cloud, const KdTree& tree, const LineFeatures& features,
                 const SymmetryDetectionOptions& options, Progress& progress);
};

// The stages, in the order DetectSymmetries runs them. Each returns Cancelled when `progress`
// was interrupted and otherwise only the errors of the calls it makes.
Status RunSegmentStage(DetectionState& s);       // whole elements as segment copies (segment_stage.cpp)
Status RunOuterLoop(DetectionState& s);          // thesis 4.5 (outer_loop_stage.cpp)
Status RunLatticeStage(DetectionState& s);       // elements without bases (lattice_stage.cpp)
Status RunMirrorStage(DetectionState& s);        // unique self-symmetric elements (mirror_stage.cpp)
Status KeepDeferredGlobals(DetectionState& s);   // deferred globals on what is left (finish_detection.cpp)
Status CompleteAllSymmetries(DetectionState& s); // every urshape under the instance maps (finish_detection.cpp)
Status VerifyAllInstances(DetectionState& s);    // instances whose points land off the scan (finish_detection.cpp)
Status CloseAllInstanceGaps(DetectionState& s);  // the bands a voxel wide (finish_detection.cpp)
void OrderByImportance(SymmetryDetection& out);  // most important first (finish_detection.cpp)

// Seconds since `t0` (the stages' timings).
double SecondsSince(std::chrono::steady_clock::time_point t0);

}  // namespace symscan
