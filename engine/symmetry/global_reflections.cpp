#include "engine/symmetry/global_reflections.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <unordered_map>

#include <Eigen/Eigenvalues>

namespace symscan {

Status GlobalReflectionOptions::Validate() const {
  if (sample_points < 50) return InvalidArgumentError("GlobalReflectionOptions.sample_points must be >= 50");
  if (!(grid_cells >= 4)) return InvalidArgumentError("GlobalReflectionOptions.grid_cells must be >= 4");
  if (!(bin_deg > 0 && bin_deg <= 45)) return InvalidArgumentError("GlobalReflectionOptions.bin_deg must be in (0, 45]");
  if (!(bin_offset > 0)) return InvalidArgumentError("GlobalReflectionOptions.bin_offset must be > 0");
  if (candidates < 1) return InvalidArgumentError("GlobalReflectionOptions.candidates must be >= 1");
  if (iterations < 1) return InvalidArgumentError("GlobalReflectionOptions.iterations must be >= 1");
  if (!(normal_tolerance_deg > 0 && normal_tolerance_deg <= 90))
    return InvalidArgumentError("GlobalReflectionOptions.normal_tolerance_deg must be in (0, 90]");
  if (!(land_tolerance_res > 0)) return InvalidArgumentError("GlobalReflectionOptions.land_tolerance_res must be > 0");
  if (!(min_support > 0 && min_support <= 1)) return InvalidArgumentError("GlobalReflectionOptions.min_support must be in (0, 1]");
  if (!(min_pin > 0 && min_pin < 1)) return InvalidArgumentError("GlobalReflectionOptions.min_pin must be in (0, 1)");
  if (!(max_slide_res >= 0)) return InvalidArgumentError("GlobalReflectionOptions.max_slide_res must be >= 0");
  if (!(max_centre_distance > 0 && max_centre_distance <= 1))
    return InvalidArgumentError("GlobalReflectionOptions.max_centre_distance must be in (0, 1]");
  if (!(merge_deg > 0)) return InvalidArgumentError("GlobalReflectionOptions.merge_deg must be > 0");
  if (!(merge_offset > 0)) return InvalidArgumentError("GlobalReflectionOptions.merge_offset must be > 0");
  return Status::Ok();
}

namespace {

// A plane {x : n.x = o} in the sample frame (centred on the samples' centroid).
struct Plane {
  Eigen::Vector3d n = Eigen::Vector3d::UnitX();
  double o = 0;
};

Eigen::Vector3d Mirror(const Plane& pl, const Eigen::Vector3d& p) { return p - 2.0 * (pl.n.dot(p) - pl.o) * pl.n; }
Eigen::Vector3d MirrorVector(const Plane& pl, const Eigen::Vector3d& v) { return v - 2.0 * pl.n.dot(v) * pl.n; }

// Two unit vectors orthogonal to n.
void Tangents(const Eigen::Vector3d& n, Eigen::Vector3d& u, Eigen::Vector3d& v) {
  u = (std::fabs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(n).normalized();
  v = n.cross(u);
}

// The sign with the largest-magnitude component positive (n and -n are one plane).
Plane Canonical(Plane pl) {
  int k = 0;
  pl.n.cwiseAbs().maxCoeff(&k);
  if (pl.n(k) < 0) pl.n = -pl.n, pl.o = -pl.o;
  return pl;
}

struct Match {
  Eigen::Vector3d p, q, nq;  // sample, its match's position and normal (sample frame)
};

class Fitter {
 public:
  Fitter(const PointCloud& cloud, const KdTree& tree, const std::vector<Eigen::Vector3d>& samples,
         const std::vector<Eigen::Vector3d>& normals, const Eigen::Vector3d& centre, double radius, double cos_normal)
      : cloud_(cloud), tree_(tree), samples_(samples), normals_(normals), centre_(centre), radius_(radius), cos_normal_(cos_normal) {}

  // Matches of the mirrored samples within `tolerance`, normals compatible.
  std::vector<Match> Matches(const Plane& pl, double tolerance) const {
    std::vector<Match> out;
    std::vector<Neighbor> nb;
    const double t2 = tolerance * tolerance;
    for (std::size_t i = 0; i < samples_.size(); ++i) {
      const Eigen::Vector3d m = Mirror(pl, samples_[i]);
      tree_.Knn((m + centre_).cast<float>(), 1, nb);
      if (nb.empty() || nb[0].second > t2) continue;
      const Eigen::Vector3d nq = cloud_.normals[nb[0].first].cast<double>();
      if (std::fabs(MirrorVector(pl, normals_[i]).dot(nq)) < cos_normal_) continue;
      out.push_back({samples_[i], cloud_.positions[nb[0].first].cast<double>() - centre_, nq});
    }
    return out;
  }

  // Normal matrix and gradient of the point-to-plane residuals over (alpha, beta, offset[, slide
  // u, slide v]); the rotation parameters are scaled by the radius so all are lengths.
  template <int N>
  void Normal(const Plane& pl, const std::vector<Match>& ms, Eigen::Matrix<double, N, N>& h, Eigen::Matrix<double, N, 1>& g,
              const Eigen::Vector2d& slide = Eigen::Vector2d::Zero()) const {
    Eigen::Vector3d u, v;
    Tangents(pl.n, u, v);
    h.setZero();
    g.setZero();
    for (const Match& m : ms) {
      const double dist = pl.n.dot(m.p) - pl.o;
      const Eigen::Vector3d mp = m.p - 2.0 * dist * pl.n + slide.x() * u + slide.y() * v;
      const double r = m.nq.dot(mp - m.q);
      Eigen::Matrix<double, N, 1> j;
      j(0) = m.nq.dot(-2.0 * ((u.dot(m.p) / radius_) * pl.n + dist * u / radius_));
      j(1) = m.nq.dot(-2.0 * ((v.dot(m.p) / radius_) * pl.n + dist * v / radius_));
      j(2) = m.nq.dot(2.0 * pl.n);
      if constexpr (N == 5) {
        j(3) = m.nq.dot(u);
        j(4) = m.nq.dot(v);
      }
      h += j * j.transpose();
      g += j * r;
    }
  }

  Plane Step(const Plane& pl, const Eigen::Vector3d& delta) const {
    Eigen::Vector3d u, v;
    Tangents(pl.n, u, v);
    Plane out;
    out.n = (pl.n + (delta(0) / radius_) * u + (delta(1) / radius_) * v).normalized();
    out.o = pl.o + delta(2);
    return out;
  }

 private:
  const PointCloud& cloud_;
  const KdTree& tree_;
  const std::vector<Eigen::Vector3d>& samples_;
  const std::vector<Eigen::Vector3d>& normals_;
  Eigen::Vector3d centre_;
  double radius_, cos_normal_;
};

// Solves h x = -g on the eigen-directions of h above `floor` x its largest eigenvalue.
template <int N>
Eigen::Matrix<double, N, 1> Solve(const Eigen::Matrix<double, N, N>& h, const Eigen::Matrix<double, N, 1>& g, double floor) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> es(h);
  const double top = es.eigenvalues().maxCoeff();
  Eigen::Matrix<double, N, 1> x = Eigen::Matrix<double, N, 1>::Zero();
  if (!(top > 0)) return x;
  for (int k = 0; k < N; ++k) {
    const double l = es.eigenvalues()(k);
    if (l <= floor * top) continue;
    const auto e = es.eigenvectors().col(k);
    x -= e * (e.dot(g) / l);
  }
  return x;
}

bool SamePlane(const Plane& a, const Plane& b, double cos_merge, double offset_tolerance) {
  const double d = a.n.dot(b.n);
  if (std::fabs(d) < cos_merge) return false;
  return std::fabs((d >= 0 ? b.o : -b.o) - a.o) <= offset_tolerance;
}

// The samples in the frame of their centroid, with unit normals.
struct Samples {
  std::vector<Eigen::Vector3d> positions, normals;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
};

// 1. One sample per grid cell (the point nearest the cell's first visitor), then a seeded
//    random subset.
Samples GridSamples(const PointCloud& cloud, const Bounds& b, double diagonal, const GlobalReflectionOptions& o) {
  std::vector<std::uint32_t> picked;
  const double cell = diagonal / o.grid_cells;
  std::unordered_map<std::uint64_t, std::uint32_t> cells;
  for (std::uint32_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f q = (cloud.positions[i] - b.min) / static_cast<float>(cell);
    const auto key = (static_cast<std::uint64_t>(q.x()) << 42) ^ (static_cast<std::uint64_t>(q.y()) << 21) ^
                     static_cast<std::uint64_t>(q.z());
    cells.emplace(key, i);
  }
  for (const auto& [key, i] : cells) picked.push_back(i);
  std::sort(picked.begin(), picked.end());
  std::mt19937_64 rng(o.seed * 0x9E3779B97F4A7C15ull + 11);
  std::shuffle(picked.begin(), picked.end(), rng);
  if (picked.size() > o.sample_points) picked.resize(o.sample_points);
  std::sort(picked.begin(), picked.end());
  Samples s;
  for (std::uint32_t i : picked) s.centre += cloud.positions[i].cast<double>();
  s.centre /= static_cast<double>(picked.size());
  for (std::uint32_t i : picked) {
    s.positions.push_back(cloud.positions[i].cast<double>() - s.centre);
    s.normals.push_back(cloud.normals[i].cast<double>().normalized());
  }
  return s;
}

// 2. Votes of mirror-compatible pairs, binned by plane; the best-voted distinct bins and the
//    planes through the centroid normal to the principal axes are the starts.
std::vector<Plane> VotedStarts(const Samples& samples, double epsilon_res, double diagonal, double cos_normal,
                               const GlobalReflectionOptions& o, GlobalReflectionStats& stats) {
  const std::vector<Eigen::Vector3d>& positions = samples.positions;
  const std::vector<Eigen::Vector3d>& normals = samples.normals;
  const double bin_n = o.bin_deg * M_PI / 180.0, bin_o = o.bin_offset * diagonal;
  struct Bin {
    std::size_t votes = 0;
    Eigen::Vector3d n_sum = Eigen::Vector3d::Zero();
    double o_sum = 0;
  };
  std::unordered_map<std::uint64_t, Bin> bins;
  const double min_gap2 = std::pow(2 * epsilon_res, 2);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    for (std::size_t j = i + 1; j < positions.size(); ++j) {
      const Eigen::Vector3d d = positions[i] - positions[j];
      const double len2 = d.squaredNorm();
      if (len2 < min_gap2) continue;
      Plane pl{d / std::sqrt(len2), 0};
      pl.o = pl.n.dot(0.5 * (positions[i] + positions[j]));
      if (std::fabs(MirrorVector(pl, normals[i]).dot(normals[j])) < cos_normal) continue;
      pl = Canonical(pl);
      const auto q = [](double x, double w) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x / w)) & 0xFFFF); };
      const std::uint64_t key = (q(pl.n.x(), bin_n) << 48) | (q(pl.n.y(), bin_n) << 32) | (q(pl.n.z(), bin_n) << 16) | q(pl.o, bin_o);
      Bin& bin = bins[key];
      ++bin.votes;
      bin.n_sum += pl.n;
      bin.o_sum += pl.o;
      ++stats.votes;
    }
  }
  std::vector<Plane> starts;
  std::vector<const Bin*> ranked;
  for (const auto& [key, bin] : bins) ranked.push_back(&bin);
  std::sort(ranked.begin(), ranked.end(), [](const Bin* a, const Bin* c) {
    if (a->votes != c->votes) return a->votes > c->votes;
    return a->o_sum < c->o_sum;  // a deterministic order for ties
  });
  const double cos_bin = std::cos(2 * bin_n);
  for (const Bin* bin : ranked) {
    if (starts.size() >= static_cast<std::size_t>(o.candidates)) break;
    const Plane pl{bin->n_sum.normalized(), bin->o_sum / static_cast<double>(bin->votes)};
    bool near = false;
    for (const Plane& s : starts) near = near || SamePlane(s, pl, cos_bin, 2 * bin_o);
    if (!near) starts.push_back(pl);
  }
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : positions) cov += p * p.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  for (int k = 0; k < 3; ++k) starts.push_back({es.eigenvectors().col(k), 0});
  return starts;
}

// What one start is judged against (step 4).
struct Judge {
  double epsilon_res, diagonal, radius, land, max_slide;
  std::size_t samples;
};

// 3. Reflective ICP from `pl`, the match tolerance shrinking to `land`.
Plane RefinePlane(const Fitter& fit, Plane pl, const Judge& j, const GlobalReflectionOptions& o) {
  double tolerance = std::max(j.land, 0.1 * j.diagonal);
  for (int it = 0; it < o.iterations; ++it) {
    const auto ms = fit.Matches(pl, tolerance);
    if (ms.size() < 10) break;
    Eigen::Matrix3d h;
    Eigen::Vector3d g;
    fit.Normal<3>(pl, ms, h, g);
    const Eigen::Vector3d delta = Solve<3>(h, g, 1e-6);
    pl = fit.Step(pl, delta);
    tolerance = std::max(j.land, 0.6 * tolerance);
    if (delta.norm() < 1e-4 * j.epsilon_res && tolerance <= j.land) break;
  }
  return pl;
}

// 4. The refined plane as a reflection, or nothing when it lacks support, is not pinned, glides
//    or misses the centroid (the reason is counted in `stats`).
std::optional<GlobalReflection> JudgePlane(const Fitter& fit, const Plane& pl, const Eigen::Vector3d& centre, const Judge& j,
                                           const GlobalReflectionOptions& o, GlobalReflectionStats& stats) {
  const auto ms = fit.Matches(pl, j.land);
  const double support = static_cast<double>(ms.size()) / static_cast<double>(j.samples);
  if (support < o.min_support || ms.size() < 10) {
    ++stats.rejected_support;
    return std::nullopt;
  }
  Eigen::Matrix3d h;
  Eigen::Vector3d g;
  fit.Normal<3>(pl, ms, h, g);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(h);
  const double top = es.eigenvalues()(2);
  GlobalReflection r;
  r.support = support;
  r.pin = top > 0 ? std::max(0.0, es.eigenvalues()(0)) / top : 0;
  int unpinned = 0;
  for (int k = 0; k < 3; ++k) unpinned += es.eigenvalues()(k) < o.min_pin * top ? 1 : 0;
  if (unpinned >= 2) {
    ++stats.rejected_unpinned;
    return std::nullopt;
  }
  double ss = 0;
  for (const Match& m : ms) ss += std::pow(m.nq.dot(Mirror(pl, m.p) - m.q), 2);
  r.rms = std::sqrt(ss / static_cast<double>(ms.size()));
  if (unpinned == 1) {
    // Unpinned turning about an axis in the plane: a surface of revolution.
    const Eigen::Vector3d e = es.eigenvectors().col(0);
    if (e.head<2>().norm() < 0.7) {
      ++stats.rejected_unpinned;
      return std::nullopt;
    }
    Eigen::Vector3d u, v;
    Tangents(pl.n, u, v);
    const Eigen::Vector3d dn = (e(0) * u + e(1) * v) / j.radius;  // the turn's change of normal
    r.axial = true;
    r.axis_direction = pl.n.cross(dn).normalized();
    // The axis point c on the plane with dn . c = d(offset): the plane turns about it.
    r.axis_point = pl.o * pl.n + (e(2) / dn.squaredNorm()) * dn + centre;
  } else {
    // Glide: the plane fitted with a slide along it; a pure reflection has none.
    Eigen::Vector2d slide = Eigen::Vector2d::Zero();
    for (int it = 0; it < 3; ++it) {
      Eigen::Matrix<double, 5, 5> h5;
      Eigen::Matrix<double, 5, 1> g5;
      fit.Normal<5>(pl, ms, h5, g5, slide);
      const Eigen::Matrix<double, 5, 1> x = Solve<5>(h5, g5, o.min_pin);
      slide += x.tail<2>();
    }
    r.slide = slide.norm();
    if (r.slide > j.max_slide) {
      ++stats.rejected_slide;
      return std::nullopt;
    }
  }
  r.normal = pl.n;
  r.offset = pl.o + pl.n.dot(centre);
  r.centre_distance = std::fabs(pl.o) / j.diagonal;
  // An axial family's axis, not its representative plane, must pass through the centroid.
  const double miss = r.axial ? (r.axis_point - centre).cross(r.axis_direction).norm() / j.diagonal : r.centre_distance;
  if (miss > o.max_centre_distance) {
    ++stats.rejected_centre;
    return std::nullopt;
  }
  return r;
}

// 5. Greedy by support: a plane parallel to a better one is dropped (a bounded object has no
//    two parallel mirror planes: together they would be a translation), and so is a member of
//    a better family or a family whose axis lies in a better plane (the plane pins what the
//    family would leave free: a mug's handle).
std::vector<GlobalReflection> SelectBySupport(std::vector<GlobalReflection> found, double diagonal,
                                              const GlobalReflectionOptions& o, GlobalReflectionStats& stats) {
  std::stable_sort(found.begin(), found.end(),
                   [](const GlobalReflection& a, const GlobalReflection& c) { return a.support > c.support; });
  const double cos_merge = std::cos(o.merge_deg * M_PI / 180.0), sin_merge = std::sin(o.merge_deg * M_PI / 180.0);
  const double near = o.merge_offset * diagonal;
  std::vector<GlobalReflection> accepted;
  for (const GlobalReflection& r : found) {
    bool conflict = false;
    for (const GlobalReflection& a : accepted) {
      if (a.axial && r.axial) {
        conflict = conflict || std::fabs(a.axis_direction.dot(r.axis_direction)) >= cos_merge;
      } else if (a.axial != r.axial) {
        const GlobalReflection& fam = a.axial ? a : r;
        const GlobalReflection& one = a.axial ? r : a;
        conflict = conflict || (std::fabs(one.normal.dot(fam.axis_direction)) <= sin_merge &&
                                std::fabs(one.normal.dot(fam.axis_point) - one.offset) <= near);
      } else {
        conflict = conflict || std::fabs(a.normal.dot(r.normal)) >= cos_merge;
      }
    }
    if (conflict) {
      ++stats.merged;
      continue;
    }
    accepted.push_back(r);
  }
  return accepted;
}

}  // namespace

StatusOr<GlobalReflectionResult> FindGlobalReflections(const PointCloud& cloud, const KdTree& tree, double epsilon_res,
                                                       double noise, const GlobalReflectionOptions& o, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(o.Validate());
  if (!cloud.has_normals()) return InvalidArgumentError("FindGlobalReflections: the cloud has no normals");
  if (!(epsilon_res > 0) || !std::isfinite(epsilon_res)) return InvalidArgumentError("FindGlobalReflections: eps_res must be > 0");
  GlobalReflectionResult result;
  if (cloud.size() < 50) return result;
  const Bounds b = ComputeBounds(cloud.positions);
  const double diagonal = b.diagonal();
  if (!(diagonal > 0)) return result;
  const Samples samples = GridSamples(cloud, b, diagonal, o);
  result.stats.samples = samples.positions.size();
  const double cos_normal = std::cos(o.normal_tolerance_deg * M_PI / 180.0);
  if (progress.was_interrupted()) return CancelledError("FindGlobalReflections: cancelled");
  const std::vector<Plane> starts = VotedStarts(samples, epsilon_res, diagonal, cos_normal, o, result.stats);
  if (progress.was_interrupted()) return CancelledError("FindGlobalReflections: cancelled");
  const Judge judge{.epsilon_res = epsilon_res, .diagonal = diagonal, .radius = 0.5 * diagonal,
                    .land = o.land_tolerance_res * epsilon_res + 3 * noise,
                    .max_slide = o.max_slide_res * epsilon_res + 3 * noise, .samples = samples.positions.size()};
  const Fitter fit(cloud, tree, samples.positions, samples.normals, samples.centre, judge.radius, cos_normal);
  std::vector<GlobalReflection> found;
  for (const Plane& start : starts) {
    ++result.stats.refined;
    const Plane pl = RefinePlane(fit, start, judge, o);
    if (auto r = JudgePlane(fit, pl, samples.centre, judge, o, result.stats)) found.push_back(*r);
  }
  result.planes = SelectBySupport(std::move(found), diagonal, o, result.stats);
  return result;
}

}  // namespace symscan
