#include "engine/symmetry/geometric_validation.h"

#include <algorithm>
#include <cmath>
#include <queue>

#include <Eigen/Eigenvalues>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "engine/preprocess/poisson_disc_subsample.h"
#include "engine/spatial/sparse_voxel_grid.h"
#include "engine/symmetry/transform_constraint.h"

namespace symscan {

Status ValidationOptions::Validate() const {
  if (!(voxel_size_res > 0)) return InvalidArgumentError("ValidationOptions.voxel_size_res must be > 0");
  if (!(comparison_radius_cells > 0)) return InvalidArgumentError("ValidationOptions.comparison_radius_cells must be > 0");
  if (!(max_normal_angle_deg > 0 && max_normal_angle_deg <= 90)) return InvalidArgumentError("ValidationOptions.max_normal_angle_deg must be in (0, 90]");
  if (!(max_offset_res > 0)) return InvalidArgumentError("ValidationOptions.max_offset_res must be > 0");
  if (reference_candidates < 1) return InvalidArgumentError("ValidationOptions.reference_candidates must be >= 1");
  if (!(offset_spread >= 0) || !std::isfinite(offset_spread)) return InvalidArgumentError("ValidationOptions.offset_spread must be >= 0");
  if (!(max_outlier_fraction >= 0 && max_outlier_fraction < 1)) return InvalidArgumentError("ValidationOptions.max_outlier_fraction must be in [0, 1)");
  if (!(max_hole_fraction >= 0 && max_hole_fraction < 1)) return InvalidArgumentError("ValidationOptions.max_hole_fraction must be in [0, 1)");
  if (min_points < 3) return InvalidArgumentError("ValidationOptions.min_points must be >= 3");
  if (max_voxels < 1) return InvalidArgumentError("ValidationOptions.max_voxels must be >= 1");
  if (max_flat_bridge < 0) return InvalidArgumentError("ValidationOptions.max_flat_bridge must be >= 0");
  if (!(flat_variation > 0 && flat_variation < 1.0 / 3.0)) return InvalidArgumentError("ValidationOptions.flat_variation must be in (0, 1/3)");
  if (!(flat_radius_comp > 0 && flat_radius_comp <= 1)) return InvalidArgumentError("ValidationOptions.flat_radius_comp must be in (0, 1]");
  if (!(flat_noise_factor >= 0)) return InvalidArgumentError("ValidationOptions.flat_noise_factor must be >= 0");
  if (!(noise >= 0) || !std::isfinite(noise)) return InvalidArgumentError("ValidationOptions.noise must be >= 0");
  if (!(fill_max_ratio >= 0) || !std::isfinite(fill_max_ratio)) return InvalidArgumentError("ValidationOptions.fill_max_ratio must be >= 0");
  if (!(fit_spacing_res >= 0) || !std::isfinite(fit_spacing_res)) return InvalidArgumentError("ValidationOptions.fit_spacing_res must be >= 0");
  if (!(fit_fraction > 0 && fit_fraction <= 1)) return InvalidArgumentError("ValidationOptions.fit_fraction must be in (0, 1]");
  if (!(seed_screen_fraction > 0 && seed_screen_fraction <= 1)) return InvalidArgumentError("ValidationOptions.seed_screen_fraction must be in (0, 1]");
  if (!(score_exponent >= 1 && score_exponent <= 2)) return InvalidArgumentError("ValidationOptions.score_exponent must be in [1, 2]");
  if (!(min_feature_support >= 0 && min_feature_support <= 1)) return InvalidArgumentError("ValidationOptions.min_feature_support must be in [0, 1]");
  if (!(min_feature_constraint >= 0 && min_feature_constraint < 1)) return InvalidArgumentError("ValidationOptions.min_feature_constraint must be in [0, 1)");
  return Status::Ok();
}

namespace {

constexpr int kParallelFits = 24;  // instances from which a voxel's plane fits run in parallel
constexpr int kMinScreenVoxels = 8;  // seed voxels with urshape geometry needed to screen instances
// A fitted plane is oriented (oriented_planes) when its points' mean normal has at least this
// component along it: a sheet seen from both sides averages to about 0, one side to about 1.
constexpr double kMinOrientedSide = 0.5;

struct Plane {
  bool hole = true;
  int claimed = 0;       // points in the sphere owned by an earlier symmetry (not used)
  double variation = 0;  // lambda_min / sum(lambda)
  double spread = 0;     // sqrt(lambda_min / n): the points' spread along the normal
  bool oriented = false; // `normal` faces the way the points' normals do (oriented_planes)
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

// Beyond the thesis (ValidationOptions::min_feature_voxels, min_feature_support,
// min_feature_constraint): flat geometry matches flat geometry under any in-plane motion, so
// only the urshape's non-flat voxels are evidence. Without enough of them, or when they are
// slippable, the symmetry is dropped (every count and label cleared); an instance that
// reproduced too few of them is dropped and its points freed.
void KeepFeatureEvidence(const PointCloud& cloud, const std::vector<std::size_t>& feature_support, double epsilon_res,
                         const ValidationOptions& o, ValidatedSymmetry& out) {
  const std::size_t k = out.instances.size();
  const auto clear = [&] {
    out.instances.resize(1);
    out.instance_points.assign(1, 0);
    out.instance_blocks.resize(1);
    out.urshape_points.clear();
    out.point_instance = PointLabels();
    out.urshape_voxels = out.filled_voxels = 0;
  };
  if (out.feature_voxels < o.min_feature_voxels) {
    out.dropped_for_evidence = k - 1;
    clear();
    return;
  }
  if (o.min_feature_constraint > 0) {
    out.feature_constraint = TransformConstraint(cloud, out.urshape_points, epsilon_res);
    if (out.feature_constraint < o.min_feature_constraint) {
      out.dropped_for_evidence = k - 1;
      clear();
      return;
    }
  }
  std::vector<std::int32_t> remap(k, -1);
  std::vector<RigidTransform> instances;
  std::vector<std::size_t> points, blocks;
  for (std::size_t i = 0; i < k; ++i) {
    const bool keep = i == 0 || static_cast<double>(feature_support[i]) >= o.min_feature_support * static_cast<double>(out.feature_voxels);
    if (!keep) continue;
    remap[i] = static_cast<std::int32_t>(instances.size());
    instances.push_back(out.instances[i]);
    points.push_back(out.instance_points[i]);
    blocks.push_back(out.instance_blocks[i]);
  }
  out.dropped_for_evidence = k - instances.size();
  if (instances.size() == k) return;
  if (instances.size() < 2) {
    clear();
    return;
  }
  std::vector<std::pair<std::uint32_t, std::int32_t>> entries;
  for (std::size_t e = 0; e < out.point_instance.labelled(); ++e) {
    const std::int32_t to = remap[static_cast<std::size_t>(out.point_instance.labels()[e])];
    if (to >= 0) entries.emplace_back(out.point_instance.points()[e], to);
  }
  out.point_instance = PointLabels(cloud.size(), std::move(entries));
  out.instances = std::move(instances);
  out.instance_points = std::move(points);
  out.instance_blocks = std::move(blocks);
}

}  // namespace

namespace {

// The scan indices of `from` that `keep` accepts, their positions and a k-d tree of them (wide
// leaves: the trees serve validation's radius queries).
template <class Indices, class Keep>
void BuildSubsetTree(const PointCloud& cloud, const Indices& from, Keep keep, std::vector<std::uint32_t>& points,
                     std::vector<Eigen::Vector3f>& positions, std::unique_ptr<KdTree>& tree) {
  tree.reset();  // it references `positions`
  points.clear();
  positions.clear();
  for (std::uint32_t j : from) {
    if (!keep(j)) continue;
    points.push_back(j);
    positions.push_back(cloud.positions[j]);
  }
  tree = std::make_unique<KdTree>(positions, KdTree::kWideLeafSize);
}

// 0, 1, ..., n - 1 as a range of scan indices.
struct AllIndices {
  std::uint32_t n;
  struct It {
    std::uint32_t j;
    std::uint32_t operator*() const { return j; }
    It& operator++() { return ++j, *this; }
    bool operator!=(const It& o) const { return j != o.j; }
  };
  It begin() const { return {0}; }
  It end() const { return {n}; }
};

}  // namespace

StatusOr<std::unique_ptr<ValidationIndex>> BuildValidationIndex(const PointCloud& cloud, const KdTree& tree,
                                                                const ValidationOptions& o, double epsilon_res,
                                                                std::uint64_t seed) {
  SYMSCAN_RETURN_IF_ERROR(o.Validate());
  if (!(epsilon_res > 0)) return InvalidArgumentError("BuildValidationIndex: epsilon_res must be > 0");
  auto index = std::unique_ptr<ValidationIndex>(new ValidationIndex(cloud, tree));
  if (cloud.empty()) return index;
  if (o.fit_spacing_res > 0) {
    SYMSCAN_ASSIGN_OR_RETURN(index->fit_points,
                             PoissonDiscSubsample(cloud.positions, {.radius = o.fit_spacing_res * epsilon_res, .seed = seed}));
  } else {
    if (o.fit_fraction >= 1) return index;
    // A hash of (seed, index) decides membership: the same subset for any thread count.
    const auto threshold = static_cast<std::uint64_t>(o.fit_fraction * 18446744073709551615.0);
    for (std::uint32_t j = 0; j < cloud.size(); ++j) {
      std::uint64_t h = (seed + 0x9E3779B97F4A7C15ull) ^ (static_cast<std::uint64_t>(j) * 0xBF58476D1CE4E5B9ull);
      h ^= h >> 31;
      h *= 0x94D049BB133111EBull;
      h ^= h >> 29;
      if (h <= threshold) index->fit_points.push_back(j);
    }
  }
  const std::vector<std::uint32_t> subset = std::move(index->fit_points);
  BuildSubsetTree(cloud, subset, [](std::uint32_t) { return true; }, index->fit_points, index->fit_positions,
                  index->fit_tree);
  return index;
}

StatusOr<bool> RefreshFreePoints(ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                                 double rebuild_fraction) {
  if (!(rebuild_fraction > 0 && rebuild_fraction <= 1))
    return InvalidArgumentError("RefreshFreePoints: rebuild_fraction must be in (0, 1]");
  if (claimed.size() != index.cloud.size())
    return InvalidArgumentError("RefreshFreePoints: claimed must have one entry per point");
  if (index.free_tree && index.free_source != claimed.data())
    return InvalidArgumentError("RefreshFreePoints: the free points were taken from another claimed vector");
  const std::size_t held = index.free_tree ? index.free_points.size() : claimed.size();
  const auto now_claimed = static_cast<std::size_t>(
      std::count_if(claimed.begin(), claimed.end(), [](std::int32_t c) { return c >= 0; }));
  // Claims only grow: the points the tree left out are all still claimed.
  const std::size_t claimed_in_tree = now_claimed - (claimed.size() - held);
  if (static_cast<double>(claimed_in_tree) <= rebuild_fraction * static_cast<double>(held)) return false;
  auto is_free = [&](std::uint32_t j) { return claimed[j] < 0; };
  BuildSubsetTree(index.cloud, AllIndices{static_cast<std::uint32_t>(claimed.size())}, is_free, index.free_points,
                  index.free_positions, index.free_tree);
  index.free_source = claimed.data();
  if (index.fit_tree)
    BuildSubsetTree(index.cloud, index.fit_points, is_free, index.free_fit_points, index.free_fit_positions,
                    index.free_fit_tree);
  return true;
}

StatusOr<ValidatedSymmetry> ValidateSymmetry(const PointCloud& cloud, const KdTree& tree,
                                             const std::vector<std::int32_t>& claimed,
                                             const Eigen::Vector3d& reference,
                                             const std::vector<RigidTransform>& transforms, double epsilon_res,
                                             const ValidationOptions& o, Progress& progress) {
  const ValidationIndex index(cloud, tree);
  return ValidateSymmetry(index, claimed, reference, transforms, epsilon_res, o, progress);
}

StatusOr<ValidatedSymmetry> ValidateSymmetry(const ValidationIndex& index,
                                             const std::vector<std::int32_t>& claimed,
                                             const Eigen::Vector3d& reference,
                                             const std::vector<RigidTransform>& transforms, double epsilon_res,
                                             const ValidationOptions& o, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(o.Validate());
  const PointCloud& cloud = index.cloud;
  const KdTree& tree = index.tree;
  if (!(epsilon_res > 0)) return InvalidArgumentError("ValidateSymmetry: epsilon_res must be > 0");
  if (!claimed.empty() && claimed.size() != cloud.size()) return InvalidArgumentError("ValidateSymmetry: claimed must have one entry per point");
  if (transforms.empty()) return InvalidArgumentError("ValidateSymmetry: needs at least one transform besides the identity");
  if (!reference.allFinite()) return InvalidArgumentError("ValidateSymmetry: reference point is not finite");
  ValidatedSymmetry out;
  out.instances.push_back(RigidTransform());
  for (const auto& t : transforms) out.instances.push_back(t);
  const int k = static_cast<int>(out.instances.size());
  std::vector<RigidTransform> inverse;
  for (const auto& t : out.instances) inverse.push_back(t.Inverse());

  const double cell = o.voxel_size_res * epsilon_res;
  const double r_comp = o.comparison_radius_cells * cell * std::sqrt(3.0);
  const double cos_max = std::cos(o.max_normal_angle_deg * M_PI / 180.0);
  const double max_offset = o.max_offset_res * epsilon_res;
  SparseVoxelGrid urshape(cell, -1);    // urshape frame: 1 = accepted, 0 = rejected/seen
  SparseVoxelGrid occupancy(cell, -1);  // scan frame: instance owning the voxel
  SparseVoxelGrid flat_steps(cell, 0);  // urshape frame: steps from non-flat accepted geometry
  out.instance_points.assign(static_cast<std::size_t>(k), 0);
  out.instance_blocks.assign(static_cast<std::size_t>(k), 0);
  auto is_free = [&](std::uint32_t j) { return claimed.empty() || claimed[j] < 0; };

  const KdTree* free_tree = index.free_tree && !claimed.empty() && claimed.data() == index.free_source ? index.free_tree.get() : nullptr;
  // Which instance claimed each point so far (out.point_instance once growth ends).
  LabelScratch point_instance(index.label_pool, cloud.size());
  std::vector<Neighbor> nb;
  // Plane of the free points (and instance `inst`'s own) within `radius` of `centre`: from the
  // thinned copy when it holds enough, otherwise from every point (holes are judged at full
  // resolution). `every`: of all points, owned or not (the surface's own shape).
  const bool oriented = o.oriented_planes && cloud.has_normals();
  auto fit_points = [&](const std::vector<Neighbor>& found, const std::uint32_t* map, int inst, bool every) {
    Plane pl;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (const auto& [jj, d2] : found) {
      const std::uint32_t j = map ? map[jj] : jj;
      if (!every && !is_free(j)) {
        ++pl.claimed;
        continue;
      }
      if (!every && point_instance[j] >= 0 && point_instance[j] != inst) continue;
      mean += cloud.positions[j].cast<double>();
      if (oriented) normal_sum += cloud.normals[j].cast<double>();
      ++n;
    }
    if (n < o.min_points) return pl;
    mean /= n;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& [jj, d2] : found) {
      const std::uint32_t j = map ? map[jj] : jj;
      if (!every && (!is_free(j) || (point_instance[j] >= 0 && point_instance[j] != inst))) continue;
      const Eigen::Vector3d q = cloud.positions[j].cast<double>() - mean;
      cov += q * q.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(cov);
    pl.hole = false;
    pl.centroid = mean;
    pl.normal = es.eigenvectors().col(0);
    const double sum = es.eigenvalues().sum();
    pl.variation = sum > 0 ? std::max(0.0, es.eigenvalues()(0)) / sum : 0.0;
    pl.spread = std::sqrt(std::max(0.0, es.eigenvalues()(0)) / n);
    if (oriented) {
      // Oriented when the points' normals mostly face one side of the plane.
      const double side = pl.normal.dot(normal_sum) / n;
      if (std::fabs(side) >= kMinOrientedSide) {
        pl.oriented = true;
        if (side < 0) pl.normal = -pl.normal;
      }
    }
    return pl;
  };
  // Query buffers per thread: with many instances a voxel's fits run in parallel.
  struct Buffers {
    std::vector<Neighbor> subset, full;
  };
  tbb::enumerable_thread_specific<Buffers> buffers;
  auto fit_radius = [&](const Eigen::Vector3d& centre, int inst, double radius, bool every = false) {
    Buffers& b = buffers.local();
    const Eigen::Vector3f q = centre.cast<float>();
    const auto r = static_cast<float>(radius);
    if (free_tree != nullptr && !every) {
      // Only free points fit (ValidationIndex::free_tree): the same planes, from the same points.
      if (index.free_fit_tree) {
        index.free_fit_tree->Radius(q, r, b.subset);
        Plane pl = fit_points(b.subset, index.free_fit_points.data(), inst, false);
        if (!pl.hole) return pl;
      }
      free_tree->Radius(q, r, b.full);
      Plane pl = fit_points(b.full, index.free_points.data(), inst, false);
      if (!pl.hole) return pl;
      // A hole is judged by whether min_points of the sphere's points are owned (kClaimed).
      pl.claimed = static_cast<int>(tree.CountWithin(q, r, static_cast<std::size_t>(o.min_points),
                                                     [&](std::uint32_t j) { return !is_free(j); }));
      return pl;
    }
    if (index.fit_tree) {
      index.fit_tree->Radius(q, r, b.subset);
      Plane pl = fit_points(b.subset, index.fit_points.data(), inst, every);
      if (!pl.hole) return pl;
    }
    tree.Radius(q, r, b.full);
    return fit_points(b.full, nullptr, inst, every);
  };
  auto fit = [&](const Eigen::Vector3d& centre, int inst) { return fit_radius(centre, inst, r_comp); };

  // Flatness of the urshape's own geometry around c, in a smaller sphere than r_comp.
  const double r_flat = o.flat_radius_comp * r_comp;
  // A plane with noise sigma shows a variation (lambda_min / sum) of about 2 sigma^2 / r^2 when
  // the sphere holds a full disc of it: the threshold is at least flat_noise_factor times that.
  const double flat_threshold = std::max(o.flat_variation, o.flat_noise_factor * 2.0 * o.noise * o.noise / (r_flat * r_flat));
  // Where that noise term dominates (noise above about 0.3 eps_res), a sphere holding less than
  // a full disc -- a voxel just in front of or behind a wall sees a small cap of it -- shows a
  // larger variation for the same noise, since the variation depends on the extent; judged by
  // it, a noisy wall's off-surface voxels came out non-flat, each restarted the flat-step
  // count, and urshapes grew across the wall into the next window. There a voxel is also flat
  // where the points spread along the normal by less than sqrt(flat_noise_factor) x sigma,
  // which does not depend on the extent. Below that noise level nothing changes.
  const bool noise_dominates = flat_threshold > o.flat_variation;
  const double noise_spread2 = o.flat_noise_factor * o.noise * o.noise;
  auto flat_plane = [&](const Plane& p) {
    return p.variation < flat_threshold || (noise_dominates && p.spread * p.spread < noise_spread2);
  };
  // A sliver of free points beside owned geometry (a wall strip along a frame an earlier
  // symmetry or another instance claimed) fits a plane poorly although the surface is flat: a
  // voxel is also flat where all the points, owned or not, are.
  auto is_flat = [&](const Eigen::Vector3d& c, const Plane& comp) {
    const Plane small = fit_radius(c, 0, r_flat);
    if (flat_plane(small.hole ? comp : small)) return true;
    const Plane every = fit_radius(c, 0, r_flat, true);
    return !every.hole && flat_plane(every);
  };

  // kClaimed: no free geometry because an earlier symmetry owns it.
  enum class Verdict { kAccept, kCollision, kNoGeometry, kClaimed, kMismatch };
  std::vector<Plane> planes(static_cast<std::size_t>(k));
  std::vector<Eigen::Vector3d> normal(static_cast<std::size_t>(k));
  std::vector<double> offset(static_cast<std::size_t>(k));
  std::vector<char> agree(static_cast<std::size_t>(k), 1);  // per instance, at the last voxel evaluated
  std::vector<char> agree_urshape(static_cast<std::size_t>(k), 0);  // with instance 0's own plane, ditto
  // Compares the instances at voxel v (thesis 4.4.1-4.4.3); `flat` is set unless kCollision /
  // kNoGeometry.
  int collided[2] = {0, 0};  // the instance and the owner of the last collision
  // Occupancy: no instance may land on a scan voxel owned by another instance.
  auto collides = [&](const Eigen::Vector3d& c) {
    for (int i = 0; i < k; ++i) {
      const std::int32_t owner = occupancy.Get(occupancy.IndexOf(out.instances[i].Apply(c)));
      if (owner >= 0 && owner != i) {
        collided[0] = i, collided[1] = owner;
        return true;
      }
    }
    return false;
  };
  auto evaluate = [&](const Eigen::Vector3i& v, bool& flat) {
    const Eigen::Vector3d c = urshape.CenterOf(v);
    if (collides(c)) return Verdict::kCollision;
    // The fits only read shared state; each writes its own plane, so any schedule gives the
    // same planes.
    // The urshape itself needs geometry here: its plane first, the others only then.
    planes[0] = fit(out.instances[0].Apply(c), 0);
    if (planes[0].hole) return planes[0].claimed >= o.min_points ? Verdict::kClaimed : Verdict::kNoGeometry;
    if (k >= kParallelFits) {
      tbb::parallel_for(1, k, [&](int i) { planes[i] = fit(out.instances[i].Apply(c), i); });
    } else {
      for (int i = 1; i < k; ++i) planes[i] = fit(out.instances[i].Apply(c), i);
    }
    flat = is_flat(c, planes[0]);
    // Each instance's plane, mapped back into the urshape, against a reference plane: the one
    // of the first reference_candidates instances that most others agree with (the thesis
    // compares all pairs; an urshape whose own sphere is cut by occlusion would otherwise make
    // every other instance an outlier).
    int holes = 0, compared = 0;
    for (int i = 0; i < k; ++i) {
      if (planes[i].hole) {
        ++holes;
        continue;
      }
      ++compared;
      normal[i] = inverse[i].ApplyToVector(planes[i].normal);
      offset[i] = normal[i].dot(c - inverse[i].Apply(planes[i].centroid));
    }
    auto agrees = [&](int r, int i) {
      const double dot = normal[r].dot(normal[i]);
      if (planes[r].oriented && planes[i].oriented && dot < cos_max) return false;
      const double tolerance = max_offset + o.offset_spread * std::max(planes[r].spread, planes[i].spread);
      return std::fabs(dot) >= cos_max && std::fabs((dot >= 0 ? offset[i] : -offset[i]) - offset[r]) <= tolerance;
    };
    int best = 0, best_agree = -1;
    for (int r = 0, tried = 0; r < k && tried < o.reference_candidates; ++r) {
      if (planes[r].hole) continue;
      ++tried;
      int n = 0;
      for (int i = 0; i < k; ++i) n += !planes[i].hole && agrees(r, i);
      if (n > best_agree) best = r, best_agree = n;
    }
    for (int i = 0; i < k; ++i) agree[i] = planes[i].hole || agrees(best, i);
    for (int i = 0; i < k; ++i) agree_urshape[i] = !planes[i].hole && agrees(0, i);
    // Fractions are of all instances, the urshape's own included (thesis 4.4.1, 4.4.3).
    if (holes > o.max_hole_fraction * k) return Verdict::kMismatch;
    if (compared < 2 || compared - best_agree > o.max_outlier_fraction * compared) return Verdict::kMismatch;
    return Verdict::kAccept;
  };
  // The voxel joins the urshape; each instance that agreed at it (`agree`, from the evaluation
  // just made) claims its image. An outlier instance leaves its geometry there free.
  std::vector<std::size_t> feature_support(static_cast<std::size_t>(k), 0);
  auto accept = [&](const Eigen::Vector3i& v, bool flat) -> Status {
    const Eigen::Vector3d c = urshape.CenterOf(v);
    urshape.Set(v, 1);
    ++out.urshape_voxels;
    if (!flat) {
      ++out.feature_voxels;
      for (int i = 0; i < k; ++i) feature_support[static_cast<std::size_t>(i)] += agree[i] && !planes[i].hole ? 1 : 0;
    }
    if (out.urshape_voxels > o.max_voxels) {
      return ResourceExhaustedError("ValidateSymmetry: urshape exceeds max_voxels = " + std::to_string(o.max_voxels));
    }
    for (int i = 0; i < k; ++i) {
      if (!agree[i]) continue;
      const Eigen::Vector3d ci = out.instances[i].Apply(c);
      occupancy.Set(occupancy.IndexOf(ci), i);
      // Only free points are assigned: the free-point tree holds them all.
      (free_tree != nullptr ? *free_tree : tree).Radius(ci.cast<float>(), static_cast<float>(0.5 * std::sqrt(3.0) * cell), nb);
      for (const auto& [jj, d2] : nb) {
        const std::uint32_t j = free_tree != nullptr ? index.free_points[jj] : jj;
        if (!is_free(j) || point_instance[j] >= 0) continue;
        if (urshape.IndexOf(inverse[i].Apply(cloud.positions[j].cast<double>())) != v) continue;
        point_instance.Set(j, i);
        ++out.instance_points[i];
        if (i == 0) out.urshape_points.push_back(j);
      }
    }
    return Status::Ok();
  };

  using Item = std::pair<double, Eigen::Vector3i>;
  auto cmp = [](const Item& a, const Item& b) {
    if (a.first != b.first) return a.first > b.first;
    return std::lexicographical_compare(b.second.data(), b.second.data() + 3, a.second.data(), a.second.data() + 3);
  };
  std::priority_queue<Item, std::vector<Item>, decltype(cmp)> queue(cmp);
  // A base's corner is the implicit corner of two lines and may lie off the surface (in front
  // of a window, inside its recess): growing starts at the scan point nearest to it.
  Eigen::Vector3d seed_point = reference;
  tree.Knn(reference.cast<float>(), 1, nb);
  if (!nb.empty()) seed_point = cloud.positions[nb[0].first].cast<double>();
  const Eigen::Vector3i start = urshape.IndexOf(seed_point);
  // Seed screening (ValidationOptions::seed_screen_fraction): nothing is accepted yet, so the
  // evaluation has no side effects.
  if (o.seed_screen_fraction < 1 && k > 2) {
    std::vector<int> against(static_cast<std::size_t>(k), 0);
    int compared = 0, accepted = 0;
    for (int dx = -2; dx <= 2; ++dx)
      for (int dy = -2; dy <= 2; ++dy)
        for (int dz = -2; dz <= 2; ++dz) {
          bool flat = false;
          const Verdict verdict = evaluate(start + Eigen::Vector3i(dx, dy, dz), flat);
          if (verdict != Verdict::kAccept && verdict != Verdict::kMismatch) continue;
          ++compared;
          accepted += verdict == Verdict::kAccept;
          for (int i = 1; i < k; ++i)
            against[i] += planes[i].hole ? (planes[i].claimed >= o.min_points ? 1 : 0) : (agree_urshape[i] ? 0 : 1);
        }
    std::vector<RigidTransform> kept;
    for (int i = 1; i < k; ++i)
      if (static_cast<double>(against[i]) <= o.seed_screen_fraction * compared) kept.push_back(out.instances[i]);
    if (accepted == 0 && compared >= kMinScreenVoxels && !kept.empty() && kept.size() + 1 < out.instances.size()) {
      ValidationOptions unscreened = o;
      unscreened.seed_screen_fraction = 1;
      return ValidateSymmetry(index, claimed, reference, kept, epsilon_res, unscreened, progress);
    }
  }
  // The seed's neighbourhood (two voxels around) is queued too, so one unlucky voxel at a
  // crease -- noisy planes, a grazing face -- does not end the growth before it starts.
  for (int dx = -2; dx <= 2; ++dx)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dz = -2; dz <= 2; ++dz) {
        const Eigen::Vector3i w = start + Eigen::Vector3i(dx, dy, dz);
        urshape.Set(w, 0);
        queue.push({(urshape.CenterOf(w) - reference).norm(), w});
      }
  std::size_t processed = 0;
  std::vector<Eigen::Vector3i> fill_seeds;  // flat voxels that matched but were too far from non-flat geometry
  while (!queue.empty()) {
    const Eigen::Vector3i v = queue.top().second;
    queue.pop();
    if ((++processed & 1023) == 0 && progress.was_interrupted()) return CancelledError("ValidateSymmetry: cancelled");
    bool flat = false;
    const Verdict verdict = evaluate(v, flat);
    out.collision_voxels += verdict == Verdict::kCollision;
    out.claimed_voxels += verdict == Verdict::kClaimed;
    out.empty_voxels += verdict == Verdict::kNoGeometry;
    if (verdict == Verdict::kCollision || verdict == Verdict::kNoGeometry || verdict == Verdict::kClaimed) continue;
    if (verdict == Verdict::kMismatch) {
      ++out.mismatch_voxels;
      for (int i = 0; i < k; ++i) out.instance_blocks[i] += agree[i] ? 0 : 1;
    }
    // A non-flat voxel restarts the count only next to non-flat urshape geometry, or across at
    // most max_flat_bridge flat voxels (ValidationOptions::max_flat_bridge).
    const int parent = flat_steps.Get(v);
    const int steps = (flat || parent > o.max_flat_bridge) ? parent + 1 : 0;
    if (steps > 0 && o.max_flat_steps >= 0 && steps > o.max_flat_steps) {
      if (flat && verdict == Verdict::kAccept) fill_seeds.push_back(v);
      continue;
    }
    if (verdict != Verdict::kAccept) continue;
    SYMSCAN_RETURN_IF_ERROR(accept(v, flat));
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const Eigen::Vector3i w = v + Eigen::Vector3i(dx, dy, dz);
          if (urshape.IsSet(w)) {
            // A voxel waiting in the queue may now be closer to non-flat geometry.
            if (urshape.Get(w) == 0 && flat_steps.Get(w) > steps) flat_steps.Set(w, steps);
            continue;
          }
          urshape.Set(w, 0);
          flat_steps.Set(w, steps);
          queue.push({(urshape.CenterOf(w) - reference).norm(), w});
        }
  }

  // Enclosed flat regions (ValidationOptions::fill_max_ratio): a 6-connected flood from each
  // seed over flat voxels that match; it is "open" (and dropped) when it reaches non-flat
  // geometry outside the urshape, another instance's voxels, a region already found open, or
  // grows beyond the size limit.
  if (o.fill_max_ratio > 0 && !fill_seeds.empty()) {
    const auto max_region = static_cast<std::size_t>(o.fill_max_ratio * static_cast<double>(out.urshape_voxels));
    enum : std::int32_t { kUnseen = 0, kMember = 1, kOpen = 2, kBoundary = 3 };
    SparseVoxelGrid fill(cell, kUnseen);
    // Where each instance sits: meeting an instance that sits where the colliding one does
    // (a window and its own mirror image) bounds a region; meeting one elsewhere (the next
    // window along the wall) means the region is the open surroundings between instances.
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (auto j : out.urshape_points) centroid += cloud.positions[j].cast<double>();
    centroid /= static_cast<double>(std::max<std::size_t>(1, out.urshape_points.size()));
    double extent = 0;
    for (auto j : out.urshape_points) extent = std::max(extent, (cloud.positions[j].cast<double>() - centroid).norm());
    std::vector<Eigen::Vector3d> centre(static_cast<std::size_t>(k));
    for (int i = 0; i < k; ++i) centre[i] = out.instances[i].Apply(centroid);
    static const int kSteps[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    std::vector<Eigen::Vector3i> region, frontier;
    for (const Eigen::Vector3i& seed : fill_seeds) {
      if (urshape.Get(seed) == 1 || fill.Get(seed) != kUnseen) continue;
      region.clear();
      frontier.assign(1, seed);
      fill.Set(seed, kMember);
      bool open = false;
      for (std::size_t head = 0; head < frontier.size() && !open; ++head) {
        if ((++processed & 1023) == 0 && progress.was_interrupted()) return CancelledError("ValidateSymmetry: cancelled");
        const Eigen::Vector3i v = frontier[head];
        bool flat = false;
        const Verdict verdict = evaluate(v, flat);
        if (verdict == Verdict::kClaimed ||
            (verdict == Verdict::kCollision && (centre[collided[0]] - centre[collided[1]]).norm() > extent)) {
          open = true;
          break;
        }
        if (verdict == Verdict::kCollision || verdict == Verdict::kNoGeometry || verdict == Verdict::kMismatch || !flat) {
          fill.Set(v, kBoundary);
          continue;
        }
        region.push_back(v);
        if (region.size() > max_region) {
          open = true;
          break;
        }
        for (const auto& st : kSteps) {
          const Eigen::Vector3i w = v + Eigen::Vector3i(st[0], st[1], st[2]);
          if (urshape.Get(w) == 1) continue;
          const std::int32_t state = fill.Get(w);
          if (state == kOpen) {
            open = true;
            break;
          }
          if (state != kUnseen) continue;
          fill.Set(w, kMember);
          frontier.push_back(w);
        }
      }
      if (open) {
        for (const auto& v : frontier)
          if (fill.Get(v) == kMember) fill.Set(v, kOpen);
        continue;
      }
      // In flood order, so where instances meet inside the region (a pane shared by a window
      // and its mirror image) each keeps the part nearer its own urshape.
      for (const auto& v : region) {
        bool flat = false;
        if (evaluate(v, flat) != Verdict::kAccept) continue;  // a collision with the region's own mirror image
        SYMSCAN_RETURN_IF_ERROR(accept(v, flat));
        ++out.filled_voxels;
      }
    }
  }
  std::sort(out.urshape_points.begin(), out.urshape_points.end());
  out.point_instance = point_instance.Labels(cloud.size());
  KeepFeatureEvidence(cloud, feature_support, epsilon_res, o, out);
  out.score = SymmetryScore(out.urshape_voxels, out.instances.size(), o);
  return out;
}

double SymmetryScore(std::size_t urshape_voxels, std::size_t instances, const ValidationOptions& options) {
  return static_cast<double>(urshape_voxels) * std::pow(static_cast<double>(instances), options.score_exponent);
}

std::size_t CoveredPoints(const ValidatedSymmetry& v) {
  std::size_t n = 0;
  for (auto c : v.instance_points) n += c;
  return n;
}

}  // namespace symscan
