#include "engine/pipeline/nothing_found.h"

#include <cstdio>

namespace symscan {

namespace {

std::string Format(const char* format, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, format, args...);
  return buf;
}

}  // namespace

std::string NothingFoundReason(const DetectResult& result, const DetectOptions& options) {
  const SymmetryDetection& d = result.detection;
  if (!d.symmetries.empty()) return {};
  const FeaturesResult& f = result.features;
  const DetectionFunnel& u = d.funnel;
  const double eps_res = f.epsilon_res.value;
  if (f.cloud.empty()) return "the input has no points";
  if (f.lines.empty())
    return Format("no feature lines: no crease or edge of the surface was found at eps_feat = %.4g (eps_res = %.4g, %s); "
                  "the surface may be smooth at that scale, or eps_res too large for the sampling (set --epsilon-res)",
                  f.epsilon_feat, eps_res, f.epsilon_res.derivation.c_str());
  if (f.bases.size() < 2)
    return Format("%zu base(s) from %zu feature-line samples in %zu clusters: matching needs at least 2 bases (pairs of "
                  "crossing line clusters); the lines are too short or too few%s",
                  f.bases.size(), f.lines.size(), f.graph.clusters.size(),
                  !f.from_mesh && f.sampling.noise > kHighNoiseRes * eps_res ? ", likely broken up by noise" : "");
  if (u.line_candidates == 0)
    return Format("%zu bases, but the inner loop matched no base onto another: no two places share the same feature-line "
                  "layout within the ICL tolerance",
                  u.bases);
  if (u.grew == 0) {
    std::string s = Format("%zu line candidates (%zu validated), but in none did the geometry around the matched lines "
                           "agree between instances",
                           u.line_candidates, u.validations);
    if (u.evidence_rejected > 0)
      s += Format("; %zu matched only on flat geometry and were dropped for lack of non-flat evidence "
                  "(min_feature_voxels = %zu)",
                  u.evidence_rejected, options.symmetry.validation.min_feature_voxels);
    return s;
  }
  if (u.deferred_global > 0 && u.below_min_points == 0)
    return Format("only a global symmetry of 2 instances covering more than %.0f %% of the points was found; it is "
                  "listed under relations (max_global_fraction)",
                  100 * options.symmetry.max_global_fraction);
  return Format("%zu candidates grew a second instance, but the largest covered %zu points, fewer than min_points = %zu "
                "(set --min-points lower for small scans or small parts)",
                u.grew, u.largest_cover, options.symmetry.min_points);
}

}  // namespace symscan
