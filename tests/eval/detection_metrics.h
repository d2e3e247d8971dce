// ScoreDetection: recall and geometric precision of a symmetry detection against a scan whose
// every point knows the element it was sampled from (tests/eval/scanner_simulation.h).
//
// Recall (strict): an element of a type with at least two scanned copies is found when one
// instance of one symmetry labels at least `cover` of its points and another instance of the
// same symmetry labels at least `cover` of another copy of that type. An element cut into
// recurring pieces, none of which covers half of it, is not found.
// Recall (loose): at least `cover` of the element's points carry one symmetry (any of its
// instances) that also labels `cover` of another copy.
//
// Precision (geometric): for every ordered pair (i, j) of instances of a symmetry, the map
// T_j * T_i^-1 must carry at least `land_fraction` of instance i's points onto the clean mesh,
// within `tolerance`; an element point must land on an element that instance j covers: j labels
// at least `landing_cover` of the element, or the element holds at least `landing_cover` of j's
// points (an instance that is a piece of a large element). Precision is the share of pairs that
// do, weighted by instance i's points.
// Labels cannot hide a wrong transform here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "tests/eval/labelled_mesh.h"
#include "tests/eval/scanner_simulation.h"

namespace symscan::eval {

// What a detection says about the scan, per input point (the scan's own order).
struct DetectionLabels {
  std::vector<int> point_symmetry;                       // -1 = none
  std::vector<int> point_instance;                       // -1 = none
  std::vector<std::vector<RigidTransform>> transforms;   // [symmetry][instance]: urshape -> scan frame
};

struct ScoreOptions {
  double tolerance = 0;            // landing distance (scan units); > 0
  double cover = 0.5;
  double land_fraction = 0.8;
  double landing_cover = 0.1;
  std::size_t min_element_points = 30;  // elements seen by fewer points are not counted
  std::size_t pair_samples = 48;        // points of instance i mapped per pair
};

struct DetectionScore {
  std::size_t eligible_elements = 0, found_strict = 0, found_loose = 0;
  double recall_strict = 0, recall_loose = 0;
  std::size_t pairs = 0, wrong_pairs = 0;
  double precision = 1;            // 1 when there are no pairs
  std::size_t symmetries = 0, instances = 0;
  std::size_t mixed_type_symmetries = 0;  // instances mostly on elements of different types
  double background_labelled = 0;  // share of background points that carry a label
  double labelled_background = 0;  // share of labelled points that are background
  double pair_weight = 0, correct_pair_weight = 0;  // precision = correct / all, pooled across scenes
  // Per symmetry: ordered instance pairs, of which wrong, and the share of its points on background.
  std::vector<std::size_t> symmetry_pairs, symmetry_wrong_pairs;
  std::vector<double> symmetry_background;
};

// INVALID_ARGUMENT when the labels do not have one entry per scan point, an instance index has
// no transform, or the tolerance is not positive.
StatusOr<DetectionScore> ScoreDetection(const LabelledMesh& mesh, const SimulatedScan& scan, const DetectionLabels& labels,
                              const ScoreOptions& options);

}  // namespace symscan::eval
