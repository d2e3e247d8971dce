#include "server/convert/parameters.h"

#include <algorithm>
#include <string>

#include "engine/pipeline/features_option_names.h"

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
  // Fields are copied as given; their bounds are the engine's (spec.Validate() below). Only the
  // server's own limits are checked here: the per-job threads and the server's max_points.
  FeaturesOptions& fo = spec.detect.features;
  SymmetryDetectionOptions& so = spec.detect.symmetry;
  if (p.has_epsilon_res()) fo.epsilon_res = p.epsilon_res();
  if (p.has_seed()) fo.seed = p.seed();
  fo.threads = max_threads;
  if (p.has_threads() && p.threads() != 0) fo.threads = p.threads() < 0 ? p.threads() : std::min(p.threads(), max_threads);
  if (p.has_max_outer()) so.max_outer = p.max_outer();
  if (p.has_min_points()) so.min_points = p.min_points();
  if (p.has_max_failed_rounds()) so.max_failed_rounds = p.max_failed_rounds();
  if (p.has_lattice_rounds()) so.lattice.rounds = p.lattice_rounds();
  if (p.has_inner_trials()) so.inner.trials = p.inner_trials();
  if (p.has_candidates()) so.candidates.candidates = p.candidates();
  if (p.has_min_match_score()) so.inner.min_match_score = p.min_match_score();
  spec.detect.reconstruct = p.reconstruct();
  switch (p.non_finite()) {
    case v1::NON_FINITE_POLICY_UNSPECIFIED:
    case v1::NON_FINITE_POLICY_DROP: spec.read.non_finite = NonFinitePolicy::kDrop; break;
    case v1::NON_FINITE_POLICY_REJECT: spec.read.non_finite = NonFinitePolicy::kReject; break;
    default: return Field("non_finite", "is not a NonFinitePolicy");
  }
  spec.read.max_points = max_points;
  if (p.has_max_points()) {
    if (p.max_points() > max_points)
      return Field("max_points", "must be <= the server's limit " + std::to_string(max_points));
    spec.read.max_points = p.max_points();
  }
  if (!p.normals().empty()) {
    auto mode = ParseNormalsMode(p.normals());
    if (!mode.ok()) return Field("normals", mode.status().message());
    fo.normals = *mode;
  }
  if (!p.spacing_statistic().empty()) {
    auto statistic = ParseSpacingStatistic(p.spacing_statistic());
    if (!statistic.ok()) return Field("spacing_statistic", statistic.status().message());
    fo.spacing_statistic = *statistic;
  }
  if (!p.mesh_lines().empty()) {
    auto mode = ParseMeshLinesMode(p.mesh_lines());
    if (!mode.ok()) return Field("mesh_lines", mode.status().message());
    fo.mesh_lines = *mode;
  }
  fo.mls_projection = p.mls_projection();
  fo.border_lines = p.border_lines();
  // The engine's message starts with the setting's name, which is the field's.
  if (Status s = spec.Validate(); !s.ok()) return InvalidArgumentError("parameters." + s.message());
  return spec;
}

}  // namespace symscan::server
