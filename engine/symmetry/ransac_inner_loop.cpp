#include "engine/symmetry/ransac_inner_loop.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <optional>
#include <queue>
#include <mutex>
#include <random>
#include <sstream>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "engine/matching/base_matching.h"
#include "engine/matching/iterative_closest_lines.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

Status InnerLoopOptions::Validate() const {
  SYMSCAN_RETURN_IF_ERROR(CheckRange("inner_trials", trials, 1, 100000));
  if (!(icl_sigma_res > 0)) return InvalidArgumentError("InnerLoopOptions.icl_sigma_res must be > 0");
  if (!(min_segment_weight > 0 && min_segment_weight < 1)) return InvalidArgumentError("InnerLoopOptions.min_segment_weight must be in (0, 1)");
  if (!(max_growth > 0 && max_growth <= 1)) return InvalidArgumentError("InnerLoopOptions.max_growth must be in (0, 1]");
  if (max_growth_segments != 0 && max_growth_segments < 3) return InvalidArgumentError("InnerLoopOptions.max_growth_segments must be 0 or >= 3");
  if (!(min_match_score >= 0) || !std::isfinite(min_match_score)) {
    std::ostringstream got;
    got << min_match_score;
    return InvalidArgumentError("min_match_score must be a finite value >= 0, got " + got.str());
  }
  if (!(duplicate_distance > 0)) return InvalidArgumentError("InnerLoopOptions.duplicate_distance must be > 0");
  if (!(descriptor_tolerance > 0)) return InvalidArgumentError("InnerLoopOptions.descriptor_tolerance must be > 0");
  if (!(exact_angle_tolerance_deg > 0 && exact_angle_tolerance_deg <= 30))
    return InvalidArgumentError("InnerLoopOptions.exact_angle_tolerance_deg must be in (0, 30]");
  if (!(exact_normal_tolerance_deg > 0 && exact_normal_tolerance_deg <= 30))
    return InvalidArgumentError("InnerLoopOptions.exact_normal_tolerance_deg must be in (0, 30]");
  if (icl_iterations < 1) return InvalidArgumentError("InnerLoopOptions.icl_iterations must be >= 1");
  if (icl_max_samples != 0 && icl_max_samples < 6) return InvalidArgumentError("InnerLoopOptions.icl_max_samples must be 0 or >= 6");
  if (icl_base_samples != 0 && icl_base_samples < 6) return InvalidArgumentError("InnerLoopOptions.icl_base_samples must be 0 or >= 6");
  if (max_candidates_per_trial < 1) return InvalidArgumentError("InnerLoopOptions.max_candidates_per_trial must be >= 1");
  if (preempt_sample != 0 && preempt_keep < 1) return InvalidArgumentError("InnerLoopOptions.preempt_keep must be >= 1 when preempt_sample is set");
  return Status::Ok();
}

namespace {

Status CheckFeatures(const LineFeatures& f) {
  if (!(f.epsilon_res > 0) || !(f.epsilon_feat > 0) || !(f.model_size > 0))
    return InvalidArgumentError("LineFeatures: epsilon_res, epsilon_feat and model_size must be > 0");
  if (f.graph.cluster_of.size() != f.lines.size()) return InvalidArgumentError("LineFeatures: graph does not match the lines");
  return Status::Ok();
}

// Everything one RunInnerLoop shares between trials (read-only, thread-safe).
class MatchContext {
 public:
  MatchContext(const LineFeatures& f, const InnerLoopOptions& o)
      : f_(f), adj_storage_(GraphAdjacency(f.graph, f.lines.size())), adj_(adj_storage_), o_(o),
        sigma_(o.icl_sigma_res * f.epsilon_res), search_radius_(static_cast<float>(3 * sigma_ + f.epsilon_feat)) {
    positions_.reserve(f.lines.size());
    for (const auto& s : f.lines) positions_.push_back(s.position);
    tree_ = std::make_unique<KdTree>(positions_);
    cos_t_ = std::cos(25.0 * M_PI / 180.0);
    cos_n_ = std::cos(60.0 * M_PI / 180.0);
    kappa_tol_ = o.descriptor_tolerance / f.epsilon_feat;
  }

  LineMatch Match(std::uint32_t b0, std::uint32_t bi) const { return Match(b0, bi, IclBaseSegments(b0)); }

  // `base_segments`: IclBaseSegments(b0), computed once for all of B0's candidates.
  LineMatch Match(std::uint32_t b0, std::uint32_t bi, const std::vector<LineSample>& base_segments) const {
    LineMatch m = MatchFrom(b0, AlignBases(f_.bases[b0], f_.bases[bi]), base_segments, f_.exact);
    m.base = bi;
    return m;
  }

  // From a predicted placement (a map composed of measured relations, some cm off): a coarse ICL
  // with `coarse` x sigma (and its candidate radius) on B0's segments brings it within reach,
  // then MatchFrom as usual.
  LineMatch AlignFrom(std::uint32_t b0, const RigidTransform& initial, double coarse) const {
    RigidTransform t = initial;
    const double sigma = coarse * sigma_;
    const IclOptions icl{.sigma = sigma, .max_distance_sigmas = 3, .curvature_tolerance = kappa_tol_,
                         .max_iterations = o_.icl_iterations,
                         .candidate_radius = static_cast<float>(3 * sigma + f_.epsilon_feat)};
    if (coarse > 1)
      if (auto r = AlignLines(IclBaseSegments(b0), f_.lines, *tree_, t, icl); r.ok()) t = r->transform;
    return MatchFrom(b0, t, IclBaseSegments(b0));
  }

  // The same from a given initial transform instead of the analytic alignment. `exact_start`:
  // the initial transform is an analytic alignment of exact lines.
  LineMatch MatchFrom(std::uint32_t b0, const RigidTransform& initial, const std::vector<LineSample>& base_segments,
                      bool exact_start = false) const {
    LineMatch m;
    m.transform = initial;
    const IclOptions icl{.sigma = sigma_, .max_distance_sigmas = 3, .curvature_tolerance = kappa_tol_,
                         .max_iterations = o_.icl_iterations, .candidate_radius = search_radius_};
    // Thesis order: analytic alignment, ICL on the base lines, growth, ICL, growth, final ICL.
    // Exact lines (a mesh's): the analytic alignment of corresponding bases is exact (to float
    // precision), so a pair is scored by one growth from it and not refined.
    if (!exact_start) {
      if (auto r = AlignLines(base_segments, f_.lines, *tree_, m.transform, icl); r.ok()) m.transform = r->transform;
    }
    for (int round = 0; round < 2; ++round) {
      m.score = Grow(b0, m.transform, m.segments);
      if (exact_start) break;
      if (m.segments.size() < 3) break;
      // Matched segments are in index order (the features' spatial order): a stride spreads the
      // subset over the whole match.
      const std::size_t n = m.segments.size();
      const std::size_t take = o_.icl_max_samples == 0 ? n : std::min(n, o_.icl_max_samples);
      std::vector<LineSample> src;
      src.reserve(take);
      for (std::size_t k = 0; k < take; ++k) src.push_back(f_.lines[m.segments[k * n / take]]);
      if (auto r = AlignLines(src, f_.lines, *tree_, m.transform, icl); r.ok()) m.transform = r->transform;
    }
    return m;
  }

  // Max displacement between two placements of B0's segments.
  double Separation(std::uint32_t b0, const RigidTransform& a, const RigidTransform& b) const {
    return Separation(BaseSegments(b0), a, b);
  }
  static double Separation(const std::vector<LineSample>& base_segments, const RigidTransform& a, const RigidTransform& b) {
    double d = 0;
    for (const auto& s : base_segments) {
      const Eigen::Vector3d p = s.position.cast<double>();
      d = std::max(d, (a.Apply(p) - b.Apply(p)).norm());
    }
    return d;
  }

  double Score(std::uint32_t b0, const RigidTransform& t) const {
    std::vector<std::uint32_t> matched;
    return Grow(b0, t, matched);
  }

  // The base's segments nearest its corner, at most icl_base_samples (0 = all): the base lines
  // themselves, for the first ICL. A base on a cornice would otherwise align the whole
  // cornice (hundreds of samples within the growth radius) for each of its candidates; growth
  // is what extends the match.
  std::vector<LineSample> IclBaseSegments(std::uint32_t b0) const {
    std::vector<LineSample> all = BaseSegments(b0);
    const std::size_t cap = o_.icl_base_samples;
    if (cap == 0 || all.size() <= cap) return all;
    const Eigen::Vector3f corner = f_.bases[b0].corner;
    std::vector<std::pair<float, std::size_t>> by_distance;
    by_distance.reserve(all.size());
    for (std::size_t i = 0; i < all.size(); ++i) by_distance.emplace_back((all[i].position - corner).squaredNorm(), i);
    std::partial_sort(by_distance.begin(), by_distance.begin() + static_cast<std::ptrdiff_t>(cap), by_distance.end());
    std::vector<std::size_t> keep;
    for (std::size_t k = 0; k < cap; ++k) keep.push_back(by_distance[k].second);
    std::sort(keep.begin(), keep.end());
    std::vector<LineSample> out;
    out.reserve(cap);
    for (std::size_t i : keep) out.push_back(all[i]);
    return out;
  }

  std::vector<LineSample> BaseSegments(std::uint32_t b0) const {
    const Base& b = f_.bases[b0];
    std::vector<LineSample> out;
    for (std::uint32_t c : {b.cluster_a, b.cluster_b})
      for (std::uint32_t s : f_.graph.clusters[c].members) {
        if ((f_.lines[s].position - b.corner).norm() > GrowthRadius()) continue;
        out.push_back(f_.lines[s]);
      }
    return out;
  }

 private:
  double GrowthRadius() const { return o_.max_growth * f_.model_size; }

  // Region growing from B0's clusters (4.3.3); returns the score, fills the matched segments.
  double Grow(std::uint32_t b0, const RigidTransform& T, std::vector<std::uint32_t>& matched) const {
    const Base& base = f_.bases[b0];
    matched.clear();
    using Item = std::pair<float, std::uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    // Per-thread marks, reset after use: a growth touches a small part of the lines.
    static thread_local std::vector<char> seen;
    static thread_local std::vector<std::uint32_t> touched;
    if (seen.size() < f_.lines.size()) seen.assign(f_.lines.size(), 0);
    touched.clear();
    auto push = [&](std::uint32_t s) {
      if (seen[s]) return;
      seen[s] = 1;
      touched.push_back(s);
      const float d = (f_.lines[s].position - base.corner).norm();
      if (d <= GrowthRadius()) queue.push({d, s});
    };
    for (std::uint32_t c : {base.cluster_a, base.cluster_b})
      for (std::uint32_t s : f_.graph.clusters[c].members) push(s);
    const double inv2s2 = 1.0 / (2.0 * sigma_ * sigma_);
    double score = 0;
    std::vector<Neighbor> nb;
    while (!queue.empty()) {
      const std::uint32_t s = queue.top().second;
      queue.pop();
      const LineSample& ls = f_.lines[s];
      const Eigen::Vector3d q = T.Apply(ls.position.cast<double>());
      const Eigen::Vector3d tq = T.ApplyToVector(ls.tangent.cast<double>());
      const Eigen::Vector3d nq = T.ApplyToVector(ls.normal.cast<double>());
      tree_->Knn(q.cast<float>(), 4, nb, search_radius_);
      double best = 3 * sigma_;
      bool found = false;
      for (const auto& [j, d2] : nb) {
        if (j == s) continue;  // a segment never supports its own match
        const LineSample& x = f_.lines[j];
        if (std::fabs(tq.dot(x.tangent.cast<double>())) < cos_t_ || nq.dot(x.normal.cast<double>()) < cos_n_) continue;
        if (std::fabs(ls.line_curvature - x.line_curvature) > kappa_tol_) continue;
        const Eigen::Vector3d r = x.position.cast<double>() - q;
        const Eigen::Vector3d t = x.tangent.cast<double>();
        const double d = (r - t * t.dot(r)).norm();
        if (d < best) best = d, found = true;
      }
      if (!found) continue;
      const double w = std::exp(-best * best * inv2s2);
      if (w < o_.min_segment_weight) continue;
      score += w;
      matched.push_back(s);
      if (o_.max_growth_segments != 0 && matched.size() >= o_.max_growth_segments) break;
      for (std::uint32_t n : adj_[s]) push(n);
    }
    for (std::uint32_t t : touched) seen[t] = 0;
    std::sort(matched.begin(), matched.end());
    return score;
  }

  const LineFeatures& f_;
  std::vector<std::vector<std::uint32_t>> adj_storage_;
  const std::vector<std::vector<std::uint32_t>>& adj_;
  const InnerLoopOptions& o_;
  double sigma_;
  float search_radius_;  // candidate targets: the 4 nearest within 3 sigma + eps_feat (see IclOptions)
  double cos_t_ = 0, cos_n_ = 0, kappa_tol_ = 0;
  std::vector<Eigen::Vector3f> positions_;
  std::unique_ptr<KdTree> tree_;
};

void ScoreCandidate(LineSymmetryCandidate& cand) {
  cand.mean_score = cand.score = 0;
  if (cand.matches.empty()) return;
  double sum = 0;
  for (const auto& m : cand.matches) sum += m.score;
  cand.mean_score = sum / static_cast<double>(cand.matches.size());
  const double instances = static_cast<double>(cand.matches.size() + 1);
  cand.score = cand.mean_score * instances * instances;  // eq. 4.3
}

// B0's candidates B1..Bn: the usable bases with matching descriptors, in index order; a
// seeded random subset when there are more than the cap.
std::vector<std::uint32_t> CandidateBases(const LineFeatures& f, const InnerLoopOptions& o, std::uint32_t base0,
                                          const std::vector<std::uint32_t>& usable, std::mt19937_64& rng) {
  const Base& b0 = f.bases[base0];
  BaseMatchOptions mo{.curvature_tolerance = o.descriptor_tolerance / f.epsilon_feat};
  if (f.exact) {
    mo.angle_tolerance = o.exact_angle_tolerance_deg * M_PI / 180.0;
    mo.normal_tolerance = 2 * std::sin(o.exact_normal_tolerance_deg * M_PI / 360.0);  // chord of the angle
  }
  std::vector<std::uint32_t> others;
  for (std::uint32_t i : usable)
    if (i != base0 && DescriptorsMatch(b0.descriptor, f.bases[i].descriptor, mo)) others.push_back(i);
  if (others.size() > o.max_candidates_per_trial) {
    std::shuffle(others.begin(), others.end(), rng);
    others.resize(o.max_candidates_per_trial);
    std::sort(others.begin(), others.end());
  }
  return others;
}

// A match of B0 against candidates[position] that scores and is not the trivial self-match.
using RawMatch = std::pair<std::size_t, LineMatch>;

// Matches B0 against candidates[k] for the given positions (ascending) and appends those that
// score and are not the trivial self-match (before duplicate suppression).
void MatchPositions(const MatchContext& ctx, const LineFeatures& f, const InnerLoopOptions& o, std::uint32_t base0,
                    const std::vector<std::uint32_t>& candidates, const std::vector<std::size_t>& positions,
                    std::vector<RawMatch>& raw) {
  if (positions.empty()) return;
  const double dup = o.duplicate_distance * f.epsilon_feat;
  const std::vector<LineSample> base_segments = ctx.BaseSegments(base0);
  const std::vector<LineSample> icl_base = ctx.IclBaseSegments(base0);
  // The candidates are matched in parallel (a refinement or a trial's full match asks for
  // hundreds from one thread) and kept in position order, for any schedule. Isolated: this
  // runs inside a cache entry's call_once, and a thread waiting for its share must not pick up
  // an outer task that asks for the same entry.
  std::vector<std::optional<LineMatch>> found(positions.size());
  tbb::this_task_arena::isolate([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, positions.size(), 8), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        LineMatch m = ctx.Match(base0, candidates[positions[i]], icl_base);
        if (m.score < o.min_match_score) continue;
        if (MatchContext::Separation(base_segments, m.transform, RigidTransform()) < dup) continue;  // the trivial self-match
        found[i] = std::move(m);
      }
    });
  });
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (found[i]) raw.emplace_back(positions[i], std::move(*found[i]));
}

// Duplicate suppression in candidate order (thesis 4.3.3): a match within duplicate_distance of
// a kept one replaces it if it scores higher and is dropped otherwise. `raw` is sorted by
// position; `keep(m)` filters it.
template <typename Keep>
LineSymmetryCandidate Deduplicate(const MatchContext& ctx, const LineFeatures& f, const InnerLoopOptions& o,
                                  std::uint32_t base0, const std::vector<RawMatch>& raw, Keep keep) {
  LineSymmetryCandidate cand;
  cand.base0 = base0;
  const double dup = o.duplicate_distance * f.epsilon_feat;
  const std::vector<LineSample> base_segments = ctx.BaseSegments(base0);
  for (const auto& [k, m] : raw) {
    if (!keep(m)) continue;
    bool replaced = false, dominated = false;
    for (auto& e : cand.matches) {
      if (MatchContext::Separation(base_segments, e.transform, m.transform) >= dup) continue;
      if (m.score > e.score) {
        e = m;
        replaced = true;
      } else {
        dominated = true;
      }
      break;
    }
    if (!replaced && !dominated) cand.matches.push_back(m);
  }
  ScoreCandidate(cand);
  return cand;
}

LineSymmetryCandidate MatchAllFrom(const MatchContext& ctx, const LineFeatures& f, const InnerLoopOptions& o,
                                   std::uint32_t base0, const std::vector<std::uint32_t>& usable, std::mt19937_64& rng) {
  const std::vector<std::uint32_t> candidates = CandidateBases(f, o, base0, usable, rng);
  std::vector<std::size_t> all(candidates.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
  std::vector<RawMatch> raw;
  MatchPositions(ctx, f, o, base0, candidates, all, raw);
  return Deduplicate(ctx, f, o, base0, raw, [](const LineMatch&) { return true; });
}

std::mt19937_64 TrialRng(std::uint64_t seed, std::uint64_t trial) {
  return std::mt19937_64(seed * 0x9E3779B97F4A7C15ull + trial * 0xBF58476D1CE4E5B9ull + 1);
}

}  // namespace

struct LineMatcher::Impl {
  Impl(const LineFeatures& f, const InnerLoopOptions& o)
      : features(f), options(o), ctx(f, o), cache(std::make_unique<CacheEntry[]>(f.bases.size())) {}
  const LineFeatures& features;
  const InnerLoopOptions& options;
  MatchContext ctx;
  // The per-B0 cache: filled once (by whichever thread asks first; the values do not depend
  // on which). The sample (for the pre-emptive estimate) first, then the rest.
  struct CacheEntry {
    std::once_flag sampled_once, full_once;
    std::vector<std::uint32_t> candidates;  // B1..Bn
    std::vector<std::size_t> sample;        // positions in `candidates` matched for the estimate
    std::vector<RawMatch> sample_raw;       // their matches (no segment lists)
    LineSymmetryCandidate candidate;        // all matches, deduplicated (no segment lists)
    std::atomic<bool> full{false};
  };
  CacheEntry& Sampled(std::uint32_t base0, const std::vector<std::uint32_t>& usable) {
    CacheEntry& e = cache[base0];
    std::call_once(e.sampled_once, [&] {
      std::mt19937_64 rng = TrialRng(options.seed, base0);
      e.candidates = CandidateBases(features, options, base0, usable, rng);
      const std::size_t n = e.candidates.size(), s = options.preempt_sample;
      std::vector<std::size_t> positions(n);
      for (std::size_t k = 0; k < n; ++k) positions[k] = k;
      if (s != 0 && n > s) {
        std::shuffle(positions.begin(), positions.end(), rng);
        positions.resize(s);
        std::sort(positions.begin(), positions.end());
      }
      e.sample = positions;
      MatchPositions(ctx, features, options, base0, e.candidates, e.sample, e.sample_raw);
      for (auto& [k, m] : e.sample_raw) m.segments = {};
    });
    return e;
  }
  CacheEntry& Full(std::uint32_t base0, const std::vector<std::uint32_t>& usable) {
    CacheEntry& e = Sampled(base0, usable);
    std::call_once(e.full_once, [&] {
      std::vector<std::size_t> rest;
      for (std::size_t k = 0, j = 0; k < e.candidates.size(); ++k) {
        if (j < e.sample.size() && e.sample[j] == k) {
          ++j;
          continue;
        }
        rest.push_back(k);
      }
      std::vector<RawMatch> raw = e.sample_raw;
      MatchPositions(ctx, features, options, base0, e.candidates, rest, raw);
      std::stable_sort(raw.begin(), raw.end(), [](const RawMatch& x, const RawMatch& y) { return x.first < y.first; });
      e.candidate = Deduplicate(ctx, features, options, base0, raw, [](const LineMatch&) { return true; });
      for (auto& m : e.candidate.matches) m.segments = {};
      e.full.store(true, std::memory_order_release);
    });
    return e;
  }
  std::unique_ptr<CacheEntry[]> cache;
};

LineMatcher::LineMatcher(const LineFeatures& features, const InnerLoopOptions& options)
    : impl_(std::make_unique<Impl>(features, options)) {}
LineMatcher::~LineMatcher() = default;

LineMatch LineMatcher::Match(std::uint32_t base0, std::uint32_t base_i) const { return impl_->ctx.Match(base0, base_i); }

LineMatch LineMatcher::Align(std::uint32_t base0, const RigidTransform& initial, double coarse) const {
  return impl_->ctx.AlignFrom(base0, initial, coarse);
}

LineSymmetryCandidate LineMatcher::MatchAll(std::uint32_t base0, const std::vector<std::uint32_t>& usable,
                                            std::uint64_t rng_seed) const {
  std::mt19937_64 rng(rng_seed);
  return MatchAllFrom(impl_->ctx, impl_->features, impl_->options, base0, usable, rng);
}

LineSymmetryCandidate LineMatcher::MatchAllCached(std::uint32_t base0, const std::vector<std::uint32_t>& usable,
                                                  const std::vector<char>& usable_flags) const {
  LineSymmetryCandidate c = impl_->Full(base0, usable).candidate;
  if (!usable_flags.empty()) {
    std::erase_if(c.matches, [&](const LineMatch& m) { return !usable_flags[m.base]; });
    ScoreCandidate(c);
  }
  return c;
}

LineMatcher::Estimate LineMatcher::EstimateCached(std::uint32_t base0, const std::vector<std::uint32_t>& usable,
                                                   const std::vector<char>& usable_flags) const {
  auto is_usable = [&](std::uint32_t b) { return usable_flags.empty() || usable_flags[b] != 0; };
  Impl::CacheEntry& e = impl_->Sampled(base0, usable);
  if (e.full.load(std::memory_order_acquire) || e.sample.size() == e.candidates.size())
    return {.score = MatchAllCached(base0, usable, usable_flags).score, .exact = true};
  const LineSymmetryCandidate c =
      Deduplicate(impl_->ctx, impl_->features, impl_->options, base0, e.sample_raw, [&](const LineMatch& m) { return is_usable(m.base); });
  std::size_t n = 0, s = 0;
  for (std::uint32_t b : e.candidates) n += is_usable(b) ? 1 : 0;
  for (std::size_t k : e.sample) s += is_usable(e.candidates[k]) ? 1 : 0;
  if (s == 0) return {.score = 0, .exact = false};
  // Matches found in the sample, scaled to all candidates; eq. 4.3 on that count.
  const double instances = 1.0 + static_cast<double>(c.matches.size()) * static_cast<double>(n) / static_cast<double>(s);
  return {.score = c.mean_score * instances * instances, .exact = false};
}

const InnerLoopOptions& LineMatcher::options() const { return impl_->options; }
const LineFeatures& LineMatcher::features() const { return impl_->features; }

double LineMatcher::Score(std::uint32_t base0, const RigidTransform& transform) const {
  return impl_->ctx.Score(base0, transform);
}

double LineMatcher::Separation(std::uint32_t base0, const RigidTransform& a, const RigidTransform& b) const {
  return impl_->ctx.Separation(base0, a, b);
}

StatusOr<LineSymmetryCandidate> RunInnerLoop(const LineMatcher& matcher, std::uint64_t seed,
                                             const std::vector<char>& usable_bases, Progress& progress) {
  const LineFeatures& features = matcher.features();
  const InnerLoopOptions& options = matcher.options();
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  SYMSCAN_RETURN_IF_ERROR(CheckFeatures(features));
  if (!usable_bases.empty() && usable_bases.size() != features.bases.size())
    return InvalidArgumentError("RunInnerLoop: usable_bases must have one entry per base");
  std::vector<std::uint32_t> usable, drawable;  // targets (flag != 0); B0s (flag 1)
  for (std::uint32_t i = 0; i < features.bases.size(); ++i) {
    if (usable_bases.empty() || usable_bases[i]) usable.push_back(i);
    if (usable_bases.empty() || usable_bases[i] == 1) drawable.push_back(i);
  }
  if (usable.size() < 2 || drawable.empty()) return LineSymmetryCandidate{};
  // Phase 1: every trial draws its B0 and estimates its score from a sample of its candidates
  // (exact where the sample is all of them or B0 was matched in full before).
  const auto trials = static_cast<std::size_t>(options.trials);
  std::vector<std::uint32_t> base0(trials);
  std::vector<LineMatcher::Estimate> estimate(trials);
  std::atomic<int> done{0};
  std::atomic<bool> stopped{false};
  const bool preempt = options.preempt_sample != 0;
  const int steps = preempt ? 2 * options.trials : options.trials;  // progress: both phases
  auto tick = [&] {
    if (progress.was_interrupted(100 * (done.fetch_add(1) + 1) / steps)) stopped = true;
  };
  tbb::parallel_for(std::size_t{0}, trials, [&](std::size_t t) {
    if (stopped) return;
    std::mt19937_64 rng = TrialRng(seed, t);
    base0[t] = drawable[std::uniform_int_distribution<std::size_t>(0, drawable.size() - 1)(rng)];
    if (preempt) {
      estimate[t] = matcher.EstimateCached(base0[t], usable, usable_bases);
    } else {
      estimate[t] = {.score = matcher.MatchAllCached(base0[t], usable, usable_bases).score, .exact = true};
    }
    tick();
  });
  if (stopped) return CancelledError("RunInnerLoop: cancelled");
  // Phase 2: the B0s of the best `preempt_keep` estimates are matched in full. The choice
  // depends only on the estimates, so the result does not depend on the schedule.
  std::vector<std::size_t> by_estimate(trials);
  for (std::size_t t = 0; t < trials; ++t) by_estimate[t] = t;
  std::stable_sort(by_estimate.begin(), by_estimate.end(),
                   [&](std::size_t a, std::size_t b) { return estimate[a].score > estimate[b].score; });
  std::vector<char> chosen(features.bases.size(), 0);
  std::vector<std::uint32_t> full;
  for (std::size_t t : by_estimate) {
    if (estimate[t].exact || !(estimate[t].score > 0)) continue;
    if (full.size() >= options.preempt_keep) break;
    if (!chosen[base0[t]]) chosen[base0[t]] = 1, full.push_back(base0[t]);
  }
  tbb::parallel_for(std::size_t{0}, full.size(), [&](std::size_t i) {
    if (stopped) return;
    matcher.MatchAllCached(full[i], usable, usable_bases);
    tick();
  });
  if (stopped) return CancelledError("RunInnerLoop: cancelled");
  LineSymmetryCandidate best;
  for (std::size_t t = 0; t < trials; ++t) {
    if (!estimate[t].exact && !chosen[base0[t]]) continue;
    LineSymmetryCandidate c = matcher.MatchAllCached(base0[t], usable, usable_bases);
    c.trial = static_cast<int>(t);
    if (c.score > best.score) best = std::move(c);  // strict: ties keep the earliest trial
  }
  return best;
}

StatusOr<LineSymmetryCandidate> RunInnerLoop(const LineFeatures& features, const InnerLoopOptions& options,
                                             const std::vector<char>& usable_bases, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  SYMSCAN_RETURN_IF_ERROR(CheckFeatures(features));
  const LineMatcher matcher(features, options);
  return RunInnerLoop(matcher, options.seed, usable_bases, progress);
}

}  // namespace symscan
