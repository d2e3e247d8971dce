// ValidateSymmetry: geometric validation by grid-based growing (thesis 4.4.1-4.4.3).
//
// Given transforms T_1..T_k (T_0 = identity is implied) that map a piece of the scan onto
// other places, grow the urshape over a voxel grid imposed on the urshape (voxel = 5 eps_res),
// starting at the reference point, in order of distance. For a voxel with centre c, every
// instance i compares the geometry inside the comparison sphere (radius r_comp = 2 x the
// cell diagonal) around T_i(c): a plane is fitted to the scan points there (holes: fewer than
// 6 points), mapped back into the urshape and compared with the urshape's own plane (normal
// within 25 deg, offset within the distance threshold). The voxel joins the urshape when at
// most 20 % of the non-hole instances mismatch and at most 30 % are holes, and when no
// instance's target region is claimed by another instance (occupancy keeps instances
// disjoint). Growing stops when no neighbour can join, so the urshape is maximal. Flat
// regions the urshape encloses are then filled (see ValidationOptions::fill_max_ratio).
//
// OpenVDB grids hold the urshape mask (urshape frame) and the instance occupancy (scan frame).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"
#include "engine/symmetry/point_labels.h"

namespace symscan {

struct ValidationOptions {
  double voxel_size_res = 5.0;        // urshape voxel in eps_res (thesis 4.4.2); > 0
  double comparison_radius_cells = 2; // r_comp in cell diagonals (thesis 4.4.2); > 0
  double max_normal_angle_deg = 25;   // thesis 4.4.1; (0, 90]
  // Beyond the thesis, off: where the scan has oriented normals, a fitted plane takes the side
  // its points' normals face, and two planes agree only when they face the same way (the thesis
  // compares unoriented planes, under which a rotation that turns a wall about an axis in its
  // own plane matches as well as a reflection). A sphere whose normals cancel (a thin sheet seen
  // from both sides) stays unoriented. Off: estimated normals flip between a thin part's
  // sides, and true matches then disagree (docs/stages/validation.md).
  bool oriented_planes = false;
  double max_offset_res = 2.0;        // plane offset threshold in eps_res (thesis 4.7.5); > 0
  // Beyond the thesis: the offset tolerance widens by this many times the larger spread of the
  // two spheres' points along their planes' normals (sqrt(lambda_min / n)). Where a sphere mixes
  // surfaces (a frame's crease, a reveal), the fitted plane's offset follows how the scan sampled
  // each surface, which differs from instance to instance with range and occlusion; on a flat
  // patch the spread is the noise and the tolerance stays max_offset_res. >= 0; 0 = thesis.
  double offset_spread = 1.0;
  double max_outlier_fraction = 0.2;  // thesis 4.4.1; [0, 1)
  // Beyond the thesis: each instance's plane is compared with a reference plane, the one of the
  // first this many instances (with geometry at the voxel) that most others agree with; the
  // thesis compares all pairs. An urshape whose own sphere is cut by occlusion would otherwise
  // make every other instance an outlier. >= 1.
  int reference_candidates = 5;
  double max_hole_fraction = 0.3;     // thesis 4.4.3 (terrestrial scans); [0, 1)
  int min_points = 6;                 // fewer points in a sphere = hole (thesis 4.4.3); >= 3
  std::size_t max_voxels = 20'000'000;// refuse to grow beyond this many urshape voxels
  // Beyond the thesis: flat voxels (surface variation below `flat_variation` in the urshape's
  // sphere, of its free points or, where those are a sliver beside owned geometry, of all
  // points) join only within this many voxel steps of non-flat urshape geometry, so instances
  // do not claim unbounded featureless surroundings (a wall, the plate) and the score counts
  // geometry that carries evidence. Negative = unlimited (the thesis' behaviour).
  int max_flat_steps = 3;
  // Beyond the thesis: non-flat geometry reached across a strip of flat voxels (the sill of the
  // window above, beyond the wall between them) restarts the flat-step count only when the
  // strip is at most this many voxels wide; beyond, it continues the count like a flat voxel.
  // Otherwise an urshape hops from element to element over the wall between them wherever that
  // wall is narrower than max_flat_steps plus two flatness radii (at a coarse eps_res a window's
  // urshape takes its whole column). >= 0; >= max_flat_steps = unlimited.
  int max_flat_bridge = 0;
  double flat_variation = 0.01;       // lambda_min / sum(lambda) of the sphere's points; (0, 1/3)
  // Flatness is judged in a sphere of this many r_comp (smaller than r_comp, so the band of
  // "non-flat" voxels around an edge stays narrow); a plane with noise sigma shows a variation
  // of about 2 sigma^2 / r^2, so the threshold is at least `flat_noise_factor` times that.
  // Where that term dominates (noise above about 0.3 eps_res), a voxel is also flat where its
  // points spread along the fitted normal by less than sqrt(flat_noise_factor) x noise: a
  // sphere holding only a small cap of a noisy wall (a voxel just off it) shows a large
  // variation for the same noise. (0, 1].
  double flat_radius_comp = 0.5;
  double flat_noise_factor = 4.0;     // >= 0
  double noise = 0;                   // scan noise std. dev. (input units), from the estimate; >= 0
  // Beyond the thesis: a flat region that the urshape encloses (a window pane inside its
  // frame, the top of a raised glyph) is filled after growing, although it lies further than
  // max_flat_steps from non-flat geometry. A 6-connected flood over flat voxels that pass the
  // instance comparison; it may be bounded by accepted urshape voxels, non-flat geometry,
  // holes, voxels that fail the comparison and instances sitting where the region's own does
  // (a window's mirror image). It is open surroundings (the wall, the plate) and dropped when
  // it reaches geometry an earlier symmetry owns or an instance sitting elsewhere (the next
  // window), or holds more than `fill_max_ratio` x the urshape's voxels. 0 = off. >= 0.
  double fill_max_ratio = 2.0;
  // The plane fits use a subset of the scan (ValidationIndex; the detection pipeline builds it).
  // Beyond the thesis: by default a Poisson disc of radius fit_spacing_res x eps_res, which
  // equalises the sampling density. A fitted plane then weighs each surface in the sphere by its
  // area, not by how densely the scanner happened to sample it: a window's down-facing reveal is
  // sampled more densely three floors up than one floor up, which tilts a count-weighted fit
  // differently in every instance. 0 = a seeded random `fit_fraction` of the points instead
  // (keeps the scan's relative densities; the estimate the thesis' full-cloud fit makes).
  double fit_spacing_res = 3.0;       // >= 0
  double fit_fraction = 0.15;         // (0, 1]; 1 = every point (with fit_spacing_res = 0)
  // Beyond the thesis: seed screening. Where no voxel of the seed (the 5x5x5 block around the
  // reference point) passes the comparison, every instance is compared with the urshape itself
  // at the seed voxels where the urshape has free geometry. An instance that disagrees there,
  // or lands on geometry an earlier symmetry owns, at more than this fraction of them is
  // dropped and the rest are validated. Line matching across a city-scale scan pairs a window
  // with windows of other designs and with windows already claimed; with them in, more than
  // max_outlier_fraction of the instances mismatch at every seed voxel and the urshape stays
  // empty. (0, 1]; 1 = off.
  double seed_screen_fraction = 0.5;
  // Beyond the thesis: evidence is counted on the urshape's non-flat voxels only (a plane
  // matches a plane under any in-plane motion: a patch of plate validates anywhere on the
  // plate). A symmetry with fewer non-flat urshape voxels than `min_feature_voxels` is not one;
  // nor is one whose urshape does not pin the transform (TransformConstraint, on cells of
  // eps_res, below `min_feature_constraint`; 0 = not checked: a strip of wall under a straight
  // cornice validates under any step along it). An instance whose plane agreed, at a voxel
  // with geometry, at fewer than `min_feature_support` of the non-flat voxels (its features
  // fell on holes or were never compared) is dropped and its points freed. The thesis keeps
  // every instance that growth did not stop.
  std::size_t min_feature_voxels = 8;   // >= 0
  // Score of a validated symmetry: urshape voxels x instances^score_exponent. The thesis
  // (4.5.1) squares the instance count, which prefers a part that recurs inside several
  // elements (a corner of every letter: 33 small instances) over the elements themselves (a
  // letter's 6 copies); with 1 the score is the area the symmetry explains. [1, 2].
  double score_exponent = 1.0;
  double min_feature_support = 0.5;     // [0, 1]
  double min_feature_constraint = 0; // [0, 1)
  Status Validate() const;
};

struct ValidatedSymmetry {
  std::vector<RigidTransform> instances;       // urshape -> scan; instances[0] = identity
  std::vector<std::uint32_t> urshape_points;   // scan points of instance 0 inside the urshape
  PointLabels point_instance;                  // per scan point: instance index or -1
  std::vector<std::size_t> instance_points;    // points claimed per instance
  std::size_t urshape_voxels = 0;              // voxel-quantised urshape size
  std::size_t filled_voxels = 0;               // of which filled as enclosed flat regions
  // Growth voxels rejected because too many instances disagreed, and per instance how many of
  // those it disagreed at: an instance that differs from the rest (a balcony window among plain
  // ones) stops the urshape wherever it differs.
  std::size_t mismatch_voxels = 0;
  std::vector<std::size_t> instance_blocks;
  // Growth voxels evaluated, by outcome (diagnostics: why an urshape stayed small).
  std::size_t collision_voxels = 0, claimed_voxels = 0, empty_voxels = 0;
  std::size_t feature_voxels = 0;       // accepted urshape voxels that are not flat
  double feature_constraint = 0;        // TransformConstraint of the urshape (when checked)
  std::size_t dropped_for_evidence = 0; // instances dropped by the feature-evidence rule
  double score = 0;                            // SymmetryScore(urshape_voxels, instances, options)
};

// urshape_voxels x instances^options.score_exponent (thesis 4.5.1 with exponent 2).
double SymmetryScore(std::size_t urshape_voxels, std::size_t instances, const ValidationOptions& options);

// Points a validated symmetry claims over all its instances.
std::size_t CoveredPoints(const ValidatedSymmetry& v);

// The scan as validation queries it: the full-resolution k-d tree (holes, point assignment)
// and, beyond the thesis, a subset for the plane fits (ValidationOptions::fit_spacing_res,
// fit_fraction), which need tens of points where a comparison sphere of r_comp = 17 eps_res
// holds ~900. A sphere with fewer than `min_points` subset points is fitted from the full cloud,
// so the hole rule is unchanged.
// Built once per scan; references `cloud` and `tree`, which must outlive it.
struct ValidationIndex {
  ValidationIndex(const PointCloud& c, const KdTree& t) : cloud(c), tree(t) {}
  const PointCloud& cloud;
  const KdTree& tree;
  std::vector<std::uint32_t> fit_points;   // the subset (scan indices, ascending); empty = none
  std::vector<Eigen::Vector3f> fit_positions;
  std::unique_ptr<KdTree> fit_tree;
  mutable LabelPool label_pool;  // the validations' per-point scratch, reused
  // Beyond the thesis: k-d trees over the points of the scan still free in `free_source` when
  // RefreshFreePoints last ran. Only free points fit a plane, so these give the same fits
  // without visiting the hundreds of points per sphere that earlier symmetries own; a sphere
  // left a hole only counts the owned points, and stops at min_points (the kClaimed verdict).
  // ValidateSymmetry uses them only for that same `claimed` vector, whose points must only
  // become claimed between refreshes (never freed), so the trees hold every free point.
  const std::int32_t* free_source = nullptr;
  std::vector<std::uint32_t> free_points;  // scan indices, ascending
  std::vector<Eigen::Vector3f> free_positions;
  std::unique_ptr<KdTree> free_tree;
  // The same for the fit subset (the fit points then free).
  std::vector<std::uint32_t> free_fit_points;
  std::vector<Eigen::Vector3f> free_fit_positions;
  std::unique_ptr<KdTree> free_fit_tree;
};
StatusOr<std::unique_ptr<ValidationIndex>> BuildValidationIndex(const PointCloud& cloud, const KdTree& tree,
                                                                const ValidationOptions& options, double epsilon_res,
                                                                std::uint64_t seed = 1);

// Rebuilds index.free_tree and free_fit_tree over the points free in `claimed` once more than
// `rebuild_fraction` of the points it holds (of the whole scan at first) have been claimed;
// returns whether it rebuilt. `claimed` must stay the same vector (its address identifies it)
// and its points must never be freed again. rebuild_fraction in (0, 1].
StatusOr<bool> RefreshFreePoints(ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                 double rebuild_fraction = 0.2);

// Validates `transforms` (T_1..T_k; T_0 = identity is implied) grown from `reference` (scan
// frame) at eps_res `epsilon_res` > 0 (thesis 4.4.1-4.4.3); runs a SymmetryGrower.
// `claimed`: per scan point, -1 if free, otherwise already owned by an earlier symmetry (the
// outer loop's "visited" marks); such points are never compared or assigned. May be empty.
// INVALID_ARGUMENT for bad options, epsilon_res <= 0, a `claimed` of the wrong size, no
// transform or a non-finite reference; RESOURCE_EXHAUSTED beyond max_voxels; CANCELLED when
// `progress` is stopped. Concurrent calls on one index are safe (its label pool is thread-safe).
StatusOr<ValidatedSymmetry> ValidateSymmetry(const ValidationIndex& index,
                                             const std::vector<std::int32_t>& claimed,
                                             const Eigen::Vector3d& reference,
                                             const std::vector<RigidTransform>& transforms, double epsilon_res,
                                             const ValidationOptions& options, Progress& progress = NullProgress());
// The same without thinning.
StatusOr<ValidatedSymmetry> ValidateSymmetry(const PointCloud& cloud, const KdTree& tree,
                                             const std::vector<std::int32_t>& claimed,
                                             const Eigen::Vector3d& reference,
                                             const std::vector<RigidTransform>& transforms, double epsilon_res,
                                             const ValidationOptions& options, Progress& progress = NullProgress());

}  // namespace symscan
