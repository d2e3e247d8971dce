#include "server/convert/parameters.h"

#include <algorithm>
#include <cmath>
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
  if (p.has_tile_size()) spec.tiling.size = p.tile_size();
  if (p.has_tile_overlap()) spec.tiling.overlap = p.tile_overlap();
  if (p.has_tile()) {
    auto tile = FromProtoTile(p.tile());
    if (!tile.ok()) return Field("tile", tile.status().message());
    spec.tile = *tile;
  }
  fo.mls_projection = p.mls_projection();
  fo.border_lines = p.border_lines();
  // The engine's message starts with the setting's name, which is the field's.
  if (Status s = spec.Validate(); !s.ok()) return InvalidArgumentError("parameters." + s.message());
  return spec;
}

v1::Tile ToProtoTile(const Tile& t) {
  v1::Tile out;
  out.set_index(t.index);
  for (int a = 0; a < 3; ++a) {
    out.add_cell(t.cell[a]);
    out.add_core_min(t.core_min[a]);
    out.add_core_max(t.core_max[a]);
    out.add_min(t.min[a]);
    out.add_max(t.max[a]);
  }
  out.add_last(t.last_x);
  out.add_last(t.last_y);
  out.add_last(t.last_z);
  return out;
}

StatusOr<Tile> FromProtoTile(const v1::Tile& p) {
  if (p.cell_size() != 3 || p.core_min_size() != 3 || p.core_max_size() != 3 || p.min_size() != 3 || p.max_size() != 3 ||
      p.last_size() != 3)
    return InvalidArgumentError("must have 3 values in each of cell, core_min, core_max, min, max and last");
  if (p.index() < 0) return InvalidArgumentError("index must be >= 0");
  Tile t;
  t.index = p.index();
  for (int a = 0; a < 3; ++a) {
    t.cell[a] = p.cell(a);
    t.core_min[a] = p.core_min(a);
    t.core_max[a] = p.core_max(a);
    t.min[a] = p.min(a);
    t.max[a] = p.max(a);
    for (double v : {t.core_min[a], t.core_max[a], t.min[a], t.max[a]})
      if (!std::isfinite(v)) return InvalidArgumentError("bounds must be finite");
    if (t.core_min[a] > t.core_max[a] || t.min[a] > t.core_min[a] || t.core_max[a] > t.max[a])
      return InvalidArgumentError("bounds must nest: min <= core_min <= core_max <= max");
  }
  t.last_x = p.last(0);
  t.last_y = p.last(1);
  t.last_z = p.last(2);
  return t;
}

}  // namespace symscan::server
