#include "server/convert/parameters.h"

#include <cmath>
#include <string>

namespace symscan::server {
namespace {

Status Field(const std::string& name, const std::string& what) {
  return InvalidArgumentError("parameters." + name + " " + what);
}

}  // namespace

StatusOr<JobSpec> ToJobSpec(v1::JobKind kind, const v1::Parameters& p, int max_threads, std::uint64_t max_points) {
  JobSpec spec;
  switch (kind) {
    case v1::JOB_KIND_UNSPECIFIED:
    case v1::JOB_KIND_DETECT: spec.kind = JobKind::kDetect; break;
    case v1::JOB_KIND_FEATURES: spec.kind = JobKind::kFeatures; break;
    default: return InvalidArgumentError("kind " + std::to_string(static_cast<int>(kind)) + " is not a JobKind");
  }
  FeaturesOptions& fo = spec.detect.features;
  SymmetryDetectionOptions& so = spec.detect.symmetry;
  if (p.has_epsilon_res()) {
    if (!std::isfinite(p.epsilon_res()) || p.epsilon_res() <= 0) return Field("epsilon_res", "must be a finite length > 0");
    fo.epsilon_res = p.epsilon_res();
  }
  if (p.has_seed()) fo.seed = p.seed();
  if (p.has_threads()) {
    if (p.threads() < 0) return Field("threads", "must be >= 0 (0 = the server's per-job limit)");
    fo.threads = p.threads() == 0 ? max_threads : std::min(p.threads(), max_threads);
  } else {
    fo.threads = max_threads;
  }
  if (p.has_max_outer()) {
    if (p.max_outer() < 1 || p.max_outer() > 100000) return Field("max_outer", "must be in [1, 100000]");
    so.max_outer = p.max_outer();
  }
  if (p.has_min_points()) {
    if (p.min_points() < 1) return Field("min_points", "must be >= 1");
    so.min_points = p.min_points();
  }
  if (p.has_max_failed_rounds()) {
    if (p.max_failed_rounds() < 1 || p.max_failed_rounds() > 1000) return Field("max_failed_rounds", "must be in [1, 1000]");
    so.max_failed_rounds = p.max_failed_rounds();
  }
  if (p.has_lattice_rounds()) {
    if (p.lattice_rounds() < 0 || p.lattice_rounds() > 1000) return Field("lattice_rounds", "must be in [0, 1000]");
    so.lattice.rounds = p.lattice_rounds();
  }
  if (p.has_trials()) {
    if (p.trials() < 1 || p.trials() > 100000) return Field("trials", "must be in [1, 100000]");
    so.inner.trials = p.trials();
  }
  if (p.has_candidates()) {
    if (p.candidates() < 1 || p.candidates() > 1000) return Field("candidates", "must be in [1, 1000]");
    so.candidates.candidates = p.candidates();
  }
  if (p.has_min_match_score()) {
    if (!std::isfinite(p.min_match_score()) || p.min_match_score() < 0) return Field("min_match_score", "must be >= 0");
    so.inner.min_match_score = p.min_match_score();
  }
  spec.detect.reconstruct = p.reconstruct();
  switch (p.non_finite()) {
    case v1::NON_FINITE_POLICY_UNSPECIFIED:
    case v1::NON_FINITE_POLICY_DROP: spec.read.non_finite = NonFinitePolicy::kDrop; break;
    case v1::NON_FINITE_POLICY_REJECT: spec.read.non_finite = NonFinitePolicy::kReject; break;
    default: return Field("non_finite", "is not a NonFinitePolicy");
  }
  spec.read.max_points = max_points;
  if (p.has_max_points()) {
    if (p.max_points() < 1) return Field("max_points", "must be >= 1");
    if (p.max_points() > max_points)
      return Field("max_points", "must be <= the server's limit " + std::to_string(max_points));
    spec.read.max_points = p.max_points();
  }
  if (p.normals() == "estimate") fo.normals = NormalsMode::kEstimate;
  else if (!p.normals().empty() && p.normals() != "auto") return Field("normals", "must be 'auto' or 'estimate'");
  if (!p.spacing().empty()) {
    auto statistic = ParseSpacingStatistic(p.spacing());
    if (!statistic.ok()) return Field("spacing", statistic.status().message());
    fo.spacing_statistic = *statistic;
  }
  if (p.mesh_lines() == "mls") fo.mesh_lines = MeshLinesMode::kMls;
  else if (!p.mesh_lines().empty() && p.mesh_lines() != "exact") return Field("mesh_lines", "must be 'exact' or 'mls'");
  fo.mls_projection = p.mls();
  // Whatever the engine's own Validate() refuses is refused at submission too.
  if (Status s = spec.Validate(); !s.ok()) return InvalidArgumentError("parameters: " + s.message());
  return spec;
}

}  // namespace symscan::server
