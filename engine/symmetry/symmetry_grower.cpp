#include "engine/symmetry/symmetry_grower.h"

#include <algorithm>
#include <cmath>
#include <queue>

#include <Eigen/Eigenvalues>
#include <tbb/parallel_for.h>

#include "engine/symmetry/feature_evidence.h"

namespace symscan {

namespace {

constexpr int kParallelFits = 24;    // instances from which a voxel's plane fits run in parallel
constexpr int kMinScreenVoxels = 8;  // seed voxels with urshape geometry needed to screen instances
// A fitted plane is oriented (oriented_planes) when its points' mean normal has at least this
// component along it: a sheet seen from both sides averages to about 0, one side to about 1.
constexpr double kMinOrientedSide = 0.5;

double FlatRadius(const ValidationOptions& o, double r_comp) { return o.flat_radius_comp * r_comp; }

// A plane with noise sigma shows a variation (lambda_min / sum) of about 2 sigma^2 / r^2 when
// the sphere holds a full disc of it: the threshold is at least flat_noise_factor times that.
double FlatThreshold(const ValidationOptions& o, double r_flat) {
  return std::max(o.flat_variation, o.flat_noise_factor * 2.0 * o.noise * o.noise / (r_flat * r_flat));
}

}  // namespace

SymmetryGrower::SymmetryGrower(const ValidationIndex& index, const std::vector<std::int32_t>& claimed,
                               const Eigen::Vector3d& reference, const std::vector<RigidTransform>& transforms,
                               double epsilon_res, const ValidationOptions& o, Progress& progress)
    : index_(index),
      cloud_(index.cloud),
      tree_(index.tree),
      claimed_(claimed),
      reference_(reference),
      transforms_(transforms),
      epsilon_res_(epsilon_res),
      o_(o),
      progress_(progress),
      free_tree_(index.free_tree && !claimed.empty() && claimed.data() == index.free_source ? index.free_tree.get() : nullptr),
      oriented_(o.oriented_planes && index.cloud.has_normals()),
      cell_(o.voxel_size_res * epsilon_res),
      r_comp_(o.comparison_radius_cells * cell_ * std::sqrt(3.0)),
      cos_max_(std::cos(o.max_normal_angle_deg * M_PI / 180.0)),
      max_offset_(o.max_offset_res * epsilon_res),
      r_flat_(FlatRadius(o, r_comp_)),
      flat_threshold_(FlatThreshold(o, r_flat_)),
      noise_spread2_(o.flat_noise_factor * o.noise * o.noise),
      // Where the noise term dominates (noise above about 0.3 eps_res), a sphere holding less
      // than a full disc -- a voxel just in front of or behind a wall sees a small cap of it --
      // shows a larger variation for the same noise, since the variation depends on the
      // extent; judged by it, a noisy wall's off-surface voxels came out non-flat, each
      // restarted the flat-step count, and urshapes grew across the wall into the next window.
      // There a voxel is also flat where the points spread along the normal by less than
      // sqrt(flat_noise_factor) x sigma, which does not depend on the extent.
      noise_dominates_(flat_threshold_ > o.flat_variation),
      urshape_(cell_, -1),
      occupancy_(cell_, -1),
      flat_steps_(cell_, 0),
      point_instance_(index.label_pool, index.cloud.size()) {
  out_.instances.push_back(RigidTransform());
  for (const auto& t : transforms) out_.instances.push_back(t);
  k_ = static_cast<int>(out_.instances.size());
  for (const auto& t : out_.instances) inverse_.push_back(t.Inverse());
  const auto k = static_cast<std::size_t>(k_);
  out_.instance_points.assign(k, 0);
  out_.instance_blocks.assign(k, 0);
  planes_.resize(k);
  normal_.resize(k);
  offset_.resize(k);
  agree_.assign(k, 1);
  agree_urshape_.assign(k, 0);
  feature_support_.assign(k, 0);
  // A base's corner is the implicit corner of two lines and may lie off the surface (in front
  // of a window, inside its recess): growing starts at the scan point nearest to it.
  Eigen::Vector3d seed_point = reference;
  tree_.Knn(reference.cast<float>(), 1, nb_);
  if (!nb_.empty()) seed_point = cloud_.positions[nb_[0].first].cast<double>();
  start_ = urshape_.IndexOf(seed_point);
}

SymmetryGrower::Plane SymmetryGrower::FitPoints(const std::vector<Neighbor>& found, const std::uint32_t* map, int inst,
                                                bool every) const {
  Plane pl;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& [jj, d2] : found) {
    const std::uint32_t j = map ? map[jj] : jj;
    if (!every && !IsFree(j)) {
      ++pl.claimed;
      continue;
    }
    if (!every && point_instance_[j] >= 0 && point_instance_[j] != inst) continue;
    mean += cloud_.positions[j].cast<double>();
    if (oriented_) normal_sum += cloud_.normals[j].cast<double>();
    ++n;
  }
  if (n < o_.min_points) return pl;
  mean /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& [jj, d2] : found) {
    const std::uint32_t j = map ? map[jj] : jj;
    if (!every && (!IsFree(j) || (point_instance_[j] >= 0 && point_instance_[j] != inst))) continue;
    const Eigen::Vector3d q = cloud_.positions[j].cast<double>() - mean;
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
  if (oriented_) {
    // Oriented when the points' normals mostly face one side of the plane.
    const double side = pl.normal.dot(normal_sum) / n;
    if (std::fabs(side) >= kMinOrientedSide) {
      pl.oriented = true;
      if (side < 0) pl.normal = -pl.normal;
    }
  }
  return pl;
}

SymmetryGrower::Plane SymmetryGrower::FitRadius(const Eigen::Vector3d& centre, int inst, double radius, bool every) const {
  Buffers& b = buffers_.local();
  const Eigen::Vector3f q = centre.cast<float>();
  const auto r = static_cast<float>(radius);
  if (free_tree_ != nullptr && !every) {
    // Only free points fit (ValidationIndex::free_tree): the same planes, from the same points.
    if (index_.free_fit_tree) {
      index_.free_fit_tree->Radius(q, r, b.subset);
      Plane pl = FitPoints(b.subset, index_.free_fit_points.data(), inst, false);
      if (!pl.hole) return pl;
    }
    free_tree_->Radius(q, r, b.full);
    Plane pl = FitPoints(b.full, index_.free_points.data(), inst, false);
    if (!pl.hole) return pl;
    // A hole is judged by whether min_points of the sphere's points are owned (kClaimed).
    pl.claimed = static_cast<int>(tree_.CountWithin(q, r, static_cast<std::size_t>(o_.min_points),
                                                    [&](std::uint32_t j) { return !IsFree(j); }));
    return pl;
  }
  if (index_.fit_tree) {
    index_.fit_tree->Radius(q, r, b.subset);
    Plane pl = FitPoints(b.subset, index_.fit_points.data(), inst, every);
    if (!pl.hole) return pl;
  }
  tree_.Radius(q, r, b.full);
  return FitPoints(b.full, nullptr, inst, every);
}

bool SymmetryGrower::FlatPlane(const Plane& p) const {
  return p.variation < flat_threshold_ || (noise_dominates_ && p.spread * p.spread < noise_spread2_);
}

// A sliver of free points beside owned geometry (a wall strip along a frame an earlier symmetry
// or another instance claimed) fits a plane poorly although the surface is flat: a voxel is
// also flat where all the points, owned or not, are.
bool SymmetryGrower::IsFlat(const Eigen::Vector3d& c, const Plane& comp) const {
  const Plane small = FitRadius(c, 0, r_flat_);
  if (FlatPlane(small.hole ? comp : small)) return true;
  const Plane every = FitRadius(c, 0, r_flat_, true);
  return !every.hole && FlatPlane(every);
}

bool SymmetryGrower::Collides(const Eigen::Vector3d& c) {
  for (int i = 0; i < k_; ++i) {
    const std::int32_t owner = occupancy_.Get(occupancy_.IndexOf(out_.instances[i].Apply(c)));
    if (owner >= 0 && owner != i) {
      collided_[0] = i, collided_[1] = owner;
      return true;
    }
  }
  return false;
}

bool SymmetryGrower::Agrees(int r, int i) const {
  const double dot = normal_[r].dot(normal_[i]);
  if (planes_[r].oriented && planes_[i].oriented && dot < cos_max_) return false;
  const double tolerance = max_offset_ + o_.offset_spread * std::max(planes_[r].spread, planes_[i].spread);
  return std::fabs(dot) >= cos_max_ && std::fabs((dot >= 0 ? offset_[i] : -offset_[i]) - offset_[r]) <= tolerance;
}

SymmetryGrower::Verdict SymmetryGrower::Evaluate(const Eigen::Vector3i& v, bool& flat) {
  const int k = k_;
  const Eigen::Vector3d c = urshape_.CenterOf(v);
  if (Collides(c)) return Verdict::kCollision;
  // The fits only read shared state; each writes its own plane, so any schedule gives the same
  // planes. The urshape itself needs geometry here: its plane first, the others only then.
  planes_[0] = Fit(out_.instances[0].Apply(c), 0);
  if (planes_[0].hole) return planes_[0].claimed >= o_.min_points ? Verdict::kClaimed : Verdict::kNoGeometry;
  if (k >= kParallelFits) {
    tbb::parallel_for(1, k, [&](int i) { planes_[i] = Fit(out_.instances[i].Apply(c), i); });
  } else {
    for (int i = 1; i < k; ++i) planes_[i] = Fit(out_.instances[i].Apply(c), i);
  }
  flat = IsFlat(c, planes_[0]);
  // Each instance's plane, mapped back into the urshape, against a reference plane: the one of
  // the first reference_candidates instances that most others agree with (the thesis compares
  // all pairs; an urshape whose own sphere is cut by occlusion would otherwise make every other
  // instance an outlier).
  int holes = 0, compared = 0;
  for (int i = 0; i < k; ++i) {
    if (planes_[i].hole) {
      ++holes;
      continue;
    }
    ++compared;
    normal_[i] = inverse_[i].ApplyToVector(planes_[i].normal);
    offset_[i] = normal_[i].dot(c - inverse_[i].Apply(planes_[i].centroid));
  }
  int best = 0, best_agree = -1;
  for (int r = 0, tried = 0; r < k && tried < o_.reference_candidates; ++r) {
    if (planes_[r].hole) continue;
    ++tried;
    int n = 0;
    for (int i = 0; i < k; ++i) n += !planes_[i].hole && Agrees(r, i);
    if (n > best_agree) best = r, best_agree = n;
  }
  for (int i = 0; i < k; ++i) agree_[i] = planes_[i].hole || Agrees(best, i);
  for (int i = 0; i < k; ++i) agree_urshape_[i] = !planes_[i].hole && Agrees(0, i);
  // Fractions are of all instances, the urshape's own included (thesis 4.4.1, 4.4.3).
  if (holes > o_.max_hole_fraction * k) return Verdict::kMismatch;
  if (compared < 2 || compared - best_agree > o_.max_outlier_fraction * compared) return Verdict::kMismatch;
  return Verdict::kAccept;
}

Status SymmetryGrower::Accept(const Eigen::Vector3i& v, bool flat) {
  const Eigen::Vector3d c = urshape_.CenterOf(v);
  urshape_.Set(v, 1);
  ++out_.urshape_voxels;
  if (!flat) {
    ++out_.feature_voxels;
    for (int i = 0; i < k_; ++i) feature_support_[static_cast<std::size_t>(i)] += agree_[i] && !planes_[i].hole ? 1 : 0;
  }
  if (out_.urshape_voxels > o_.max_voxels) {
    return ResourceExhaustedError("ValidateSymmetry: urshape exceeds max_voxels = " + std::to_string(o_.max_voxels));
  }
  for (int i = 0; i < k_; ++i) {
    if (!agree_[i]) continue;
    const Eigen::Vector3d ci = out_.instances[i].Apply(c);
    occupancy_.Set(occupancy_.IndexOf(ci), i);
    // Only free points are assigned: the free-point tree holds them all.
    (free_tree_ != nullptr ? *free_tree_ : tree_).Radius(ci.cast<float>(), static_cast<float>(0.5 * std::sqrt(3.0) * cell_), nb_);
    for (const auto& [jj, d2] : nb_) {
      const std::uint32_t j = free_tree_ != nullptr ? index_.free_points[jj] : jj;
      if (!IsFree(j) || point_instance_[j] >= 0) continue;
      if (urshape_.IndexOf(inverse_[i].Apply(cloud_.positions[j].cast<double>())) != v) continue;
      point_instance_.Set(j, i);
      ++out_.instance_points[i];
      if (i == 0) out_.urshape_points.push_back(j);
    }
  }
  return Status::Ok();
}

Status SymmetryGrower::CheckInterrupted() {
  if ((++processed_ & 1023) == 0 && progress_.was_interrupted()) return CancelledError("ValidateSymmetry: cancelled");
  return Status::Ok();
}

std::optional<std::vector<RigidTransform>> SymmetryGrower::ScreenSeed() {
  if (!(o_.seed_screen_fraction < 1 && k_ > 2)) return std::nullopt;
  // Nothing is accepted yet, so the evaluations have no side effects.
  std::vector<int> against(static_cast<std::size_t>(k_), 0);
  int compared = 0, accepted = 0;
  for (int dx = -2; dx <= 2; ++dx)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dz = -2; dz <= 2; ++dz) {
        bool flat = false;
        const Verdict verdict = Evaluate(start_ + Eigen::Vector3i(dx, dy, dz), flat);
        if (verdict != Verdict::kAccept && verdict != Verdict::kMismatch) continue;
        ++compared;
        accepted += verdict == Verdict::kAccept;
        for (int i = 1; i < k_; ++i)
          against[i] += planes_[i].hole ? (planes_[i].claimed >= o_.min_points ? 1 : 0) : (agree_urshape_[i] ? 0 : 1);
      }
  std::vector<RigidTransform> kept;
  for (int i = 1; i < k_; ++i)
    if (static_cast<double>(against[i]) <= o_.seed_screen_fraction * compared) kept.push_back(out_.instances[i]);
  if (accepted == 0 && compared >= kMinScreenVoxels && !kept.empty() && kept.size() + 1 < out_.instances.size()) return kept;
  return std::nullopt;
}

Status SymmetryGrower::Grow() {
  using Item = std::pair<double, Eigen::Vector3i>;
  auto cmp = [](const Item& a, const Item& b) {
    if (a.first != b.first) return a.first > b.first;
    return std::lexicographical_compare(b.second.data(), b.second.data() + 3, a.second.data(), a.second.data() + 3);
  };
  std::priority_queue<Item, std::vector<Item>, decltype(cmp)> queue(cmp);
  // The seed's neighbourhood (two voxels around) is queued too, so one unlucky voxel at a
  // crease -- noisy planes, a grazing face -- does not end the growth before it starts.
  for (int dx = -2; dx <= 2; ++dx)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dz = -2; dz <= 2; ++dz) {
        const Eigen::Vector3i w = start_ + Eigen::Vector3i(dx, dy, dz);
        urshape_.Set(w, 0);
        queue.push({(urshape_.CenterOf(w) - reference_).norm(), w});
      }
  while (!queue.empty()) {
    const Eigen::Vector3i v = queue.top().second;
    queue.pop();
    SYMSCAN_RETURN_IF_ERROR(CheckInterrupted());
    bool flat = false;
    const Verdict verdict = Evaluate(v, flat);
    out_.collision_voxels += verdict == Verdict::kCollision;
    out_.claimed_voxels += verdict == Verdict::kClaimed;
    out_.empty_voxels += verdict == Verdict::kNoGeometry;
    if (verdict == Verdict::kCollision || verdict == Verdict::kNoGeometry || verdict == Verdict::kClaimed) continue;
    if (verdict == Verdict::kMismatch) {
      ++out_.mismatch_voxels;
      for (int i = 0; i < k_; ++i) out_.instance_blocks[i] += agree_[i] ? 0 : 1;
    }
    // A non-flat voxel restarts the count only next to non-flat urshape geometry, or across at
    // most max_flat_bridge flat voxels (ValidationOptions::max_flat_bridge).
    const int parent = flat_steps_.Get(v);
    const int steps = (flat || parent > o_.max_flat_bridge) ? parent + 1 : 0;
    if (steps > 0 && o_.max_flat_steps >= 0 && steps > o_.max_flat_steps) {
      if (flat && verdict == Verdict::kAccept) fill_seeds_.push_back(v);
      continue;
    }
    if (verdict != Verdict::kAccept) continue;
    SYMSCAN_RETURN_IF_ERROR(Accept(v, flat));
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const Eigen::Vector3i w = v + Eigen::Vector3i(dx, dy, dz);
          if (urshape_.IsSet(w)) {
            // A voxel waiting in the queue may now be closer to non-flat geometry.
            if (urshape_.Get(w) == 0 && flat_steps_.Get(w) > steps) flat_steps_.Set(w, steps);
            continue;
          }
          urshape_.Set(w, 0);
          flat_steps_.Set(w, steps);
          queue.push({(urshape_.CenterOf(w) - reference_).norm(), w});
        }
  }
  return Status::Ok();
}

ValidatedSymmetry SymmetryGrower::Finish() {
  std::sort(out_.urshape_points.begin(), out_.urshape_points.end());
  out_.point_instance = point_instance_.Labels(cloud_.size());
  KeepFeatureEvidence(cloud_, feature_support_, epsilon_res_, o_, out_);
  out_.score = SymmetryScore(out_.urshape_voxels, out_.instances.size(), o_);
  return std::move(out_);
}

}  // namespace symscan
