#include "engine/pipeline/features_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include <spdlog/spdlog.h>

#include "engine/core/threading.h"
#include "engine/pipeline/line_fragmentation_probe.h"
#include "engine/pipeline/peak_memory.h"
#include "engine/preprocess/estimate_normals.h"
#include "engine/preprocess/mean_curvature.h"
#include "engine/preprocess/mesh_parts.h"
#include "engine/preprocess/mls_projection.h"
#include "engine/preprocess/orient_normals.h"
#include "engine/preprocess/smooth_normals.h"
#include "engine/spatial/kd_tree.h"
#include "engine/spatial/morton_order.h"

namespace symscan {

Status FeaturesOptions::Validate() const {
  if (epsilon_res && (!(*epsilon_res > 0) || !std::isfinite(*epsilon_res)))
    return InvalidArgumentError("epsilon_res must be a positive finite length");
  if (!(epsilon_feat_factor >= 1 && epsilon_feat_factor <= 50)) return InvalidArgumentError("epsilon_feat_factor must be in [1, 50]");
  if (!(fine_fallback_ratio >= 0 && fine_fallback_ratio < 1)) return InvalidArgumentError("fine_fallback_ratio must be in [0, 1)");
  if (!(thin_fallback_factor >= 0 && thin_fallback_factor < 1)) return InvalidArgumentError("thin_fallback_factor must be in [0, 1)");
  if (normal_k_neighbors < 3 || normal_k_neighbors > 1000) return InvalidArgumentError("normal_k_neighbors must be in [3, 1000]");
  if (!(normal_sigma_spacings > 0)) return InvalidArgumentError("normal_sigma_spacings must be > 0");
  if (curvature_k_neighbors < 6 || curvature_k_neighbors > 1000) return InvalidArgumentError("curvature_k_neighbors must be in [6, 1000]");
  if (!(straight_model_curvature >= 0)) return InvalidArgumentError("straight_model_curvature must be >= 0");
  if (!(cluster_gap >= 0)) return InvalidArgumentError("cluster_gap must be >= 0");
  if (!(base_pair_distance > 0)) return InvalidArgumentError("base_pair_distance must be > 0");
  if (!(exact_base_pair_distance > 0)) return InvalidArgumentError("exact_base_pair_distance must be > 0");
  if (!(normal_smoothing > 0 && normal_smoothing <= 20)) return InvalidArgumentError("normal_smoothing must be in (0, 20]");
  if (normal_smoothing_neighbors < 4 || normal_smoothing_neighbors > 1000) return InvalidArgumentError("normal_smoothing_neighbors must be in [4, 1000]");
  if (!(normal_smoothing_max_angle > 0 && normal_smoothing_max_angle <= 90)) return InvalidArgumentError("normal_smoothing_max_angle must be in (0, 90]");
  if (!(noisy.normal_smoothing_max_angle > 0 && noisy.normal_smoothing_max_angle <= 90)) return InvalidArgumentError("noisy.normal_smoothing_max_angle must be in (0, 90]");
  if (!(noisy.above_noise_res > 0)) return InvalidArgumentError("noisy.above_noise_res must be > 0");
  if (!(noisy.normal_smoothing > 0 && noisy.normal_smoothing <= 20)) return InvalidArgumentError("noisy.normal_smoothing must be in (0, 20]");
  if (noisy.smoothing_neighbors < 4 || noisy.smoothing_neighbors > 1000) return InvalidArgumentError("noisy.smoothing_neighbors must be in [4, 1000]");
  if (!(noisy.max_slippage_ratio > 0 && noisy.max_slippage_ratio <= 1)) return InvalidArgumentError("noisy.max_slippage_ratio must be in (0, 1]");
  if (!(noisy.straight_curvature >= 0)) return InvalidArgumentError("noisy.straight_curvature must be >= 0");
  if (!(noisy.normal_flip_cos >= -1 && noisy.normal_flip_cos <= 0)) return InvalidArgumentError("noisy.normal_flip_cos must be in [-1, 0]");
  if (!(noisy.probe_fraction > 0 && noisy.probe_fraction <= 1)) return InvalidArgumentError("noisy.probe_fraction must be in (0, 1]");
  if (!(noisy.probe_block_feat >= 5) || !std::isfinite(noisy.probe_block_feat)) return InvalidArgumentError("noisy.probe_block_feat must be >= 5");
  if (!(graph_distance_tolerance > 0 && graph_distance_tolerance <= 10)) return InvalidArgumentError("graph_distance_tolerance must be in (0, 10]");
  if (threads < 0 || threads > 1024) return InvalidArgumentError("threads must be in [0, 1024]");
  SYMSCAN_RETURN_IF_ERROR(sampling.Validate());
  SYMSCAN_RETURN_IF_ERROR(mesh_sampling.Validate());
  SYMSCAN_RETURN_IF_ERROR(bases.Validate());
  // Fields derived at run time (eps_feat, tolerances) are validated once filled in.
  MlsLineOptions l = lines;
  l.epsilon_feat = 1;
  SYMSCAN_RETURN_IF_ERROR(l.Validate());
  FeatureGraphOptions g = graph;
  g.distance_tolerance = g.curvature_tolerance = 1;
  SYMSCAN_RETURN_IF_ERROR(g.Validate());
  return Status::Ok();
}

namespace {

class StageClock {
 public:
  StageClock(FeaturesResult& r, Progress& p) : r_(r), p_(p) {}
  void Begin(const std::string& stage) {
    stage_ = stage;
    p_.start(stage);
    t0_ = std::chrono::steady_clock::now();
  }
  void End() {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    r_.timings.push_back({stage_, s});
    p_.end();
    spdlog::debug("features: {} took {:.3f} s", stage_, s);
  }

 private:
  FeaturesResult& r_;
  Progress& p_;
  std::string stage_;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace

namespace {

// FeaturesOptions::fine_fallback_ratio and thin_fallback_factor: when the lines give fewer
// than 2 bases, finer scales are tried in turn (the spacing alone, then a smaller eps_feat at
// either eps_res) and the first that gives at least 2 bases is kept. `extract` recomputes
// r.lines, r.graph and r.bases at r.epsilon_res / r.epsilon_feat.
template <typename Extract>
Status FineFallback(FeaturesResult& r, const FeaturesOptions& options, Extract&& extract) {
  if (!r.epsilon_res.estimated || r.bases.size() >= 2) return Status::Ok();
  // The spacing statistic eps_res would have used without the noise term.
  SamplingEstimate quiet = r.sampling;
  quiet.noise = 0;
  SYMSCAN_ASSIGN_OR_RETURN(const EpsilonResChoice spacing_only, ChooseEpsilonRes(quiet, std::nullopt, options.spacing_statistic));
  const double coarse = r.epsilon_res.value;
  const bool finer_res = options.fine_fallback_ratio > 0 && spacing_only.value > 0 &&
                         spacing_only.value < options.fine_fallback_ratio * coarse;
  std::vector<std::pair<double, double>> scales;  // (eps_res, eps_feat factor)
  if (finer_res) scales.emplace_back(spacing_only.value, options.epsilon_feat_factor);
  if (options.thin_fallback_factor > 0) {
    const double factor = std::max(1.0, options.thin_fallback_factor * options.epsilon_feat_factor);
    scales.emplace_back(coarse, factor);
    if (finer_res) scales.emplace_back(spacing_only.value, factor);
  }
  if (scales.empty()) return Status::Ok();
  const EpsilonResChoice coarse_choice = r.epsilon_res;
  const double coarse_feat = r.epsilon_feat;
  std::vector<LineSample> lines = std::move(r.lines);
  FeatureGraph graph = std::move(r.graph);
  std::vector<Base> bases = std::move(r.bases);
  const MlsLineResult line_stats = r.line_stats;
  const BorderLineResult border_stats = r.border_stats;
  for (const auto& [eps, factor] : scales) {
    r.epsilon_res.value = eps;
    r.epsilon_feat = factor * eps;
    SYMSCAN_RETURN_IF_ERROR(extract());
    const bool keep = r.bases.size() >= 2;
    spdlog::info("features: eps_res = {:.6g}, eps_feat = {:.6g} gave {} bases; eps_res = {:.6g}, eps_feat = {:.6g} gives {} "
                 "({} line samples){}",
                 coarse, coarse_feat, bases.size(), eps, r.epsilon_feat, r.bases.size(), r.lines.size(), keep ? ": kept" : "");
    if (keep) {
      std::ostringstream s;
      s.precision(6);
      s << coarse_choice.derivation << "; it gave " << bases.size() << " bases, so eps_res = " << eps
        << (eps < coarse ? " (the spacing alone)" : "") << " with eps_feat = " << r.epsilon_feat << " is used";
      r.epsilon_res.derivation = s.str();
      return Status::Ok();
    }
  }
  r.epsilon_res = coarse_choice;
  r.epsilon_feat = coarse_feat;
  r.lines = std::move(lines);
  r.graph = std::move(graph);
  r.bases = std::move(bases);
  r.line_stats = line_stats;
  r.border_stats = border_stats;
  return Status::Ok();
}

// One run of the features pipeline, stage by stage, on the thread limit RunFeatures set.
// Every stage records its timing through `clock_`, in the order the stages run.
class FeaturesRun {
 public:
  FeaturesRun(const FeaturesOptions& options, Progress& progress) : o_(options), progress_(progress), clock_(r_, progress) {}

  StatusOr<FeaturesResult> Run(ScanData input) {
    try {
      SYMSCAN_RETURN_IF_ERROR(Stages(input));
    } catch (const std::bad_alloc&) {
      return ResourceExhaustedError("RunFeatures: out of memory");
    } catch (const std::exception& e) {
      return InternalError(std::string("RunFeatures: ") + e.what());
    }
    r_.peak_memory_mb = PeakMemoryMb();
    r_.warnings = FeatureWarnings(r_);
    for (const std::string& w : r_.warnings) spdlog::warn("features: {}", w);
    return std::move(r_);
  }

 private:
  Status Stages(ScanData& input) {
    SYMSCAN_RETURN_IF_ERROR(TakeInput(input));
    SpatialSort();
    SYMSCAN_RETURN_IF_ERROR(EstimateScale());
    if (progress_.was_interrupted()) return CancelledError("RunFeatures: cancelled");
    SYMSCAN_RETURN_IF_ERROR(NormalsAndCurvature());
    if (r_.from_mesh && o_.mesh_lines == MeshLinesMode::kExact) {
      r_.exact_lines = true;
      return MeshLines(*input.mesh);
    }
    return ScanLines();
  }

  // The points the pipeline works on: the mesh's samples, or the scan's own points.
  Status TakeInput(ScanData& input) {
    if (input.mesh && !input.mesh->faces.empty()) {
      clock_.Begin("sample_mesh");
      MeshSamplingOptions mo = o_.mesh_sampling;
      mo.seed = o_.seed;
      SYMSCAN_ASSIGN_OR_RETURN(auto ms, SampleMesh(*input.mesh, mo, progress_));
      r_.cloud = std::move(ms.cloud);
      r_.from_mesh = true;
      const MeshParts parts = FindMeshParts(*input.mesh);
      r_.point_part.reserve(ms.faces.size());
      for (std::uint32_t f : ms.faces) r_.point_part.push_back(parts.face_part[f]);
      clock_.End();
    } else {
      r_.cloud = std::move(input.cloud);
      r_.source_index = std::move(input.source_index);
      r_.classification = std::move(input.classification);
    }
    if (r_.cloud.size() < 50) {
      return FailedPreconditionError("RunFeatures: the input has " + std::to_string(r_.cloud.size()) +
                                     " usable points; at least 50 are needed");
    }
    return Status::Ok();
  }

  // Z-order storage makes every neighbourhood query cache-friendly (4x faster k-NN on
  // unordered scans); input_index maps back to the input order.
  void SpatialSort() {
    clock_.Begin("spatial_sort");
    const Bounds b = ComputeBounds(r_.cloud.positions);
    const double cell = std::max(static_cast<double>(b.diagonal()) / 2.0e6, 1e-6);
    r_.input_index = MortonOrder(r_.cloud.positions, cell);
    auto permute = [&](auto& v) {
      if (v.size() != r_.input_index.size()) return;
      std::remove_reference_t<decltype(v)> out(v.size());
      for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[r_.input_index[i]];
      v = std::move(out);
    };
    permute(r_.cloud.positions);
    permute(r_.cloud.normals);
    permute(r_.cloud.intensity);
    permute(r_.cloud.colors);
    permute(r_.point_part);
    clock_.End();
  }

  // The k-d tree, the sampling statistics and the scales eps_res and eps_feat.
  Status EstimateScale() {
    clock_.Begin("kd_tree");
    tree_ = std::make_unique<KdTree>(r_.cloud.positions);
    clock_.End();

    clock_.Begin("estimate_sampling");
    SamplingEstimateOptions so = o_.sampling;
    so.seed = o_.seed;
    SYMSCAN_ASSIGN_OR_RETURN(r_.sampling, EstimateSampling(r_.cloud, *tree_, so));
    SYMSCAN_ASSIGN_OR_RETURN(r_.epsilon_res, ChooseEpsilonRes(r_.sampling, o_.epsilon_res, o_.spacing_statistic));
    r_.epsilon_feat = o_.epsilon_feat_factor * r_.epsilon_res.value;
    clock_.End();
    spdlog::info("features: {} points, epsilon_res = {:.6g} ({})", r_.cloud.size(), r_.epsilon_res.value,
                 r_.epsilon_res.derivation);
    return Status::Ok();
  }

  // Normals (estimated and oriented unless the input's are used), the optional MLS
  // projection and mean curvature. One k-NN pass serves normals, their orientation and mean
  // curvature (each asks for the same nearest neighbours of every point).
  Status NormalsAndCurvature() {
    const NormalOrientationOptions orientation{.scanner_position = r_.cloud.scanner_position};
    clock_.Begin("neighbors");
    std::optional<NeighborTable> neighbors;
    {
      const std::size_t k = std::max({static_cast<std::size_t>(o_.normal_k_neighbors),
                                      static_cast<std::size_t>(o_.curvature_k_neighbors),
                                      static_cast<std::size_t>(orientation.k_neighbors) + 1});
      SYMSCAN_ASSIGN_OR_RETURN(auto table, NeighborTable::Build(*tree_, k, progress_));
      neighbors.emplace(std::move(table));
    }
    clock_.End();
    if (!r_.cloud.has_normals() || o_.normals == NormalsMode::kEstimate) {
      clock_.Begin("normals");
      SYMSCAN_ASSIGN_OR_RETURN(auto normals, EstimateNormals(r_.cloud, *neighbors,
                                                             {.k_neighbors = o_.normal_k_neighbors,
                                                              .sigma = o_.normal_sigma_spacings * r_.sampling.spacing},
                                                             progress_));
      clock_.End();
      clock_.Begin("orient_normals");
      SYMSCAN_ASSIGN_OR_RETURN(r_.cloud.normals, OrientNormals(r_.cloud, *neighbors, std::move(normals), orientation, progress_));
      r_.normals_estimated = true;
      clock_.End();
    }
    if (o_.mls_projection) {
      clock_.Begin("mls_projection");
      SYMSCAN_ASSIGN_OR_RETURN(r_.cloud, MlsProject(r_.cloud, *tree_, {.sigma = 2.0 * r_.sampling.spacing}, progress_));
      tree_ = std::make_unique<KdTree>(r_.cloud.positions);
      neighbors.reset();  // the points moved
      clock_.End();
    }
    clock_.Begin("mean_curvature");
    const MeanCurvatureOptions curvature{.k_neighbors = o_.curvature_k_neighbors,
                                         .sigma = o_.normal_sigma_spacings * r_.sampling.spacing};
    if (neighbors) {
      SYMSCAN_ASSIGN_OR_RETURN(r_.mean_curvature, EstimateMeanCurvature(r_.cloud, *neighbors, curvature, progress_));
    } else {
      SYMSCAN_ASSIGN_OR_RETURN(r_.mean_curvature, EstimateMeanCurvature(r_.cloud, *tree_, curvature, progress_));
    }
    neighbors.reset();
    clock_.End();
    return Status::Ok();
  }

  // Exact crease, border and intersection lines of the mesh, then the graph and bases.
  Status MeshLines(const TriangleMesh& mesh) {
    clock_.Begin("mesh_feature_lines");
    MeshFeatureLineOptions mo = o_.mesh_feature_lines;
    mo.spacing = 0.5 * r_.epsilon_feat;
    SYMSCAN_ASSIGN_OR_RETURN(r_.mesh_line_stats, ExtractMeshFeatureLines(mesh, mo, progress_));
    r_.lines = std::move(r_.mesh_line_stats.samples);
    r_.mesh_line_stats.samples.clear();
    clock_.End();
    return GraphAndBases("");
  }

  // Thesis settings first; a noisy scan whose lines came out in pieces (fewer than 2 samples
  // per cluster) is extracted again with FeaturesOptions::noisy. On a noisy scan a probe
  // decides that first where it can (NoisyFeatureOptions::probe_fraction).
  Status ScanLines() {
    const bool noisy = IsNoisyScan();
    if (noisy && o_.noisy.probe_fraction < 1) SYMSCAN_RETURN_IF_ERROR(ProbeFragmentation());
    if (r_.noise_adapted) {
      SYMSCAN_RETURN_IF_ERROR(ExtractLines(true));
      SYMSCAN_RETURN_IF_ERROR(GraphAndBases("_noisy"));
    } else {
      SYMSCAN_RETURN_IF_ERROR(ExtractLines(false));
      SYMSCAN_RETURN_IF_ERROR(GraphAndBases(""));
    }
    const bool fragmented = r_.lines.size() < 2 * r_.graph.clusters.size();
    if (noisy && fragmented && !r_.noise_adapted) {
      spdlog::info("features: noise {:.3g} is {:.2f} eps_res and the lines are in pieces ({} samples in {} clusters, {} bases): "
                   "extracting them again with the noisy-scan settings",
                   r_.sampling.noise, r_.sampling.noise / r_.epsilon_res.value, r_.lines.size(), r_.graph.clusters.size(),
                   r_.bases.size());
      r_.noise_adapted = true;
      SYMSCAN_RETURN_IF_ERROR(ExtractLines(true));
      SYMSCAN_RETURN_IF_ERROR(GraphAndBases("_noisy"));
    }
    return FineFallback(r_, o_, [&] {
      SYMSCAN_RETURN_IF_ERROR(ExtractLines(r_.noise_adapted));
      return GraphAndBases("_fine");
    });
  }

  bool IsNoisyScan() const { return r_.sampling.noise > o_.noisy.above_noise_res * r_.epsilon_res.value; }

  // The fragmentation probe on a share of the scan: sets line_probe, line_probed and
  // noise_adapted.
  Status ProbeFragmentation() {
    clock_.Begin("line_probe");
    LineProbeOptions po{.block_feat = o_.noisy.probe_block_feat, .fraction = o_.noisy.probe_fraction,
                        .smoothing_sigma = o_.normal_smoothing * r_.epsilon_res.value,
                        .smoothing_neighbors = o_.normal_smoothing_neighbors,
                        .smoothing_max_angle = o_.noisy.normal_smoothing_max_angle, .lines = o_.lines,
                        .graph = GraphOptions(), .seed = o_.seed};
    po.lines.epsilon_feat = r_.epsilon_feat;
    po.lines.seed = o_.seed;
    SYMSCAN_ASSIGN_OR_RETURN(r_.line_probe, ProbeLineFragmentation(r_.cloud, po, progress_));
    clock_.End();
    r_.line_probed = r_.line_probe.samples >= o_.noisy.probe_min_samples;
    const bool pieces = r_.line_probe.samples < 2 * r_.line_probe.clusters;
    spdlog::info("features: noise {:.3g} is {:.2f} eps_res; probe of {} points: {} line samples in {} clusters{}",
                 r_.sampling.noise, r_.sampling.noise / r_.epsilon_res.value, r_.line_probe.probed_points,
                 r_.line_probe.samples, r_.line_probe.clusters,
                 !r_.line_probed ? " (too few to decide: the default extraction decides)"
                                 : (pieces ? ": the lines would come out in pieces, extracting them with the noisy-scan settings"
                                           : ": the lines hold together"));
    r_.noise_adapted = r_.line_probed && pieces;
    return Status::Ok();
  }

  // Lines are extracted on band-limited normals (thesis 3.1.1); the output keeps the
  // unsmoothed ones.
  Status ExtractLines(bool noisy) {
    const std::string suffix = noisy ? "_noisy" : "";
    MlsLineOptions lo = o_.lines;
    double smoothing = o_.normal_smoothing;
    int smoothing_neighbors = o_.normal_smoothing_neighbors;
    // Bilateral smoothing needs normals that scatter well within its angle on one surface; on a
    // noisy scan they do not (NoisyFeatureOptions::normal_smoothing_max_angle).
    const double smoothing_max_angle = IsNoisyScan() ? o_.noisy.normal_smoothing_max_angle : o_.normal_smoothing_max_angle;
    if (noisy) {
      smoothing = o_.noisy.normal_smoothing;
      smoothing_neighbors = o_.noisy.smoothing_neighbors;
      lo.max_slippage_ratio = o_.noisy.max_slippage_ratio;
      lo.straight_curvature = o_.noisy.straight_curvature;
      lo.normal_flip_cos = o_.noisy.normal_flip_cos;
    }
    clock_.Begin("smooth_normals" + suffix);
    PointCloud smoothed;
    smoothed.origin = r_.cloud.origin;
    smoothed.positions = r_.cloud.positions;
    SYMSCAN_ASSIGN_OR_RETURN(smoothed.normals,
                             SmoothNormals(r_.cloud, *tree_, {.sigma = smoothing * r_.epsilon_res.value, .max_neighbors = smoothing_neighbors,
                                                             .max_angle_deg = smoothing_max_angle}, progress_));
    clock_.End();
    clock_.Begin("line_features" + suffix);
    lo.epsilon_feat = r_.epsilon_feat;
    lo.seed = o_.seed;
    SYMSCAN_ASSIGN_OR_RETURN(r_.line_stats, ExtractMlsLineFeatures(smoothed, *tree_, lo, progress_));
    r_.lines = std::move(r_.line_stats.samples);
    r_.line_stats.samples.clear();
    clock_.End();
    r_.border_stats = {};
    if (!o_.border_lines) return Status::Ok();
    clock_.Begin("border_lines" + suffix);
    BorderLineOptions bo = o_.border;
    bo.epsilon_res = r_.epsilon_res.value;
    bo.epsilon_feat = r_.epsilon_feat;
    bo.noise = r_.sampling.noise;
    bo.seed = o_.seed;
    SYMSCAN_ASSIGN_OR_RETURN(r_.border_stats, ExtractBorderLineFeatures(smoothed, *tree_, r_.lines, bo, progress_));
    r_.lines.insert(r_.lines.end(), r_.border_stats.samples.begin(), r_.border_stats.samples.end());
    r_.border_stats.samples.clear();
    clock_.End();
    return Status::Ok();
  }

  // Graph tolerances at the current eps_res / eps_feat.
  FeatureGraphOptions GraphOptions() const {
    FeatureGraphOptions go = o_.graph;
    go.distance_tolerance = o_.graph_distance_tolerance * r_.epsilon_res.value;
    go.curvature_tolerance = 0.1 / r_.epsilon_feat;
    go.straight_model_curvature = o_.straight_model_curvature / r_.epsilon_feat;
    go.max_cluster_gap = o_.cluster_gap * r_.epsilon_feat;
    return go;
  }

  Status GraphAndBases(const std::string& suffix) {
    clock_.Begin("feature_graph" + suffix);
    SYMSCAN_ASSIGN_OR_RETURN(r_.graph, BuildFeatureGraph(r_.lines, GraphOptions(), progress_));
    clock_.End();
    clock_.Begin("bases" + suffix);
    BaseOptions bo = o_.bases;
    const double pair = r_.exact_lines ? o_.exact_base_pair_distance : o_.base_pair_distance;
    if (!bo.max_pair_distance) bo.max_pair_distance = pair * r_.epsilon_feat;
    if (!bo.far_pair_distance) bo.far_pair_distance = 2 * *bo.max_pair_distance;
    if (r_.exact_lines) bo.far_partners = 0;  // no corner samples go missing on a mesh
    SYMSCAN_ASSIGN_OR_RETURN(r_.bases, ExtractBases(r_.lines, r_.graph, bo));
    r_.bases_used = bo;
    clock_.End();
    return Status::Ok();
  }

  const FeaturesOptions& o_;
  Progress& progress_;
  FeaturesResult r_;
  StageClock clock_;  // records into r_.timings
  std::unique_ptr<KdTree> tree_;
};

}  // namespace

std::vector<std::string> FeatureWarnings(const FeaturesResult& r) {
  std::vector<std::string> out;
  if (r.bases.size() >= kFewBases) return out;
  std::string w = "only " + std::to_string(r.bases.size()) + " bases (pairs of feature-line clusters) from " +
                  std::to_string(r.lines.size()) + " line samples in " + std::to_string(r.graph.clusters.size()) +
                  " clusters: too few for symmetry detection to match";
  const double ratio = r.epsilon_res.value > 0 ? r.sampling.noise / r.epsilon_res.value : 0;
  char buf[256];
  if (r.lines.empty()) {
    std::snprintf(buf, sizeof buf, "; no sharp features at eps_feat = %.4g", r.epsilon_feat);
    w += buf;
  } else if (!r.from_mesh && ratio > kHighNoiseRes) {
    std::snprintf(buf, sizeof buf,
                  "; the scan's noise is estimated at %.2f eps_res (%.4g), and above about %.1f eps_res feature lines on "
                  "thin features break into short pieces that form no bases%s",
                  ratio, r.sampling.noise, kHighNoiseRes, r.noise_adapted ? " (the noisy-scan line settings were used)" : "");
    w += buf;
  }
  out.push_back(std::move(w));
  return out;
}

StatusOr<FeaturesResult> RunFeatures(ScanData input, const FeaturesOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  std::optional<StatusOr<FeaturesResult>> out;
  ThreadLimit(options.threads).Run([&] { out.emplace(FeaturesRun(options, progress).Run(std::move(input))); });
  return std::move(*out);
}

}  // namespace symscan
