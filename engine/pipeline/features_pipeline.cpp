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
  return Status::Ok();
}

StatusOr<FeaturesResult> RunFeaturesCapped(ScanData input, const FeaturesOptions& options, Progress& progress) {
  FeaturesResult r;
  StageClock clock(r, progress);
  try {
    if (input.mesh && !input.mesh->faces.empty()) {
      clock.Begin("sample_mesh");
      MeshSamplingOptions mo = options.mesh_sampling;
      mo.seed = options.seed;
      SYMSCAN_ASSIGN_OR_RETURN(auto ms, SampleMesh(*input.mesh, mo, progress));
      r.cloud = std::move(ms.cloud);
      r.from_mesh = true;
      clock.End();
    } else {
      r.cloud = std::move(input.cloud);
      r.source_index = std::move(input.source_index);
      r.classification = std::move(input.classification);
    }
    if (r.cloud.size() < 50) {
      return FailedPreconditionError("RunFeatures: the input has " + std::to_string(r.cloud.size()) +
                                     " usable points; at least 50 are needed");
    }
    // Z-order storage makes every neighbourhood query cache-friendly (4x faster k-NN on
    // unordered scans); input_index maps back to the input order.
    clock.Begin("spatial_sort");
    {
      const Bounds b = ComputeBounds(r.cloud.positions);
      const double cell = std::max(static_cast<double>(b.diagonal()) / 2.0e6, 1e-6);
      r.input_index = MortonOrder(r.cloud.positions, cell);
      auto permute = [&](auto& v) {
        if (v.size() != r.input_index.size()) return;
        std::remove_reference_t<decltype(v)> out(v.size());
        for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[r.input_index[i]];
        v = std::move(out);
      };
      permute(r.cloud.positions);
      permute(r.cloud.normals);
      permute(r.cloud.intensity);
      permute(r.cloud.colors);
    }
    clock.End();
    clock.Begin("kd_tree");
    auto tree = std::make_unique<KdTree>(r.cloud.positions);
    clock.End();

    clock.Begin("estimate_sampling");
    SamplingEstimateOptions so = options.sampling;
    so.seed = options.seed;
    SYMSCAN_ASSIGN_OR_RETURN(r.sampling, EstimateSampling(r.cloud, *tree, so));
    SYMSCAN_ASSIGN_OR_RETURN(r.epsilon_res, ChooseEpsilonRes(r.sampling, options.epsilon_res, options.spacing_statistic));
    r.epsilon_feat = options.epsilon_feat_factor * r.epsilon_res.value;
    clock.End();
    spdlog::info("features: {} points, epsilon_res = {:.6g} ({})", r.cloud.size(), r.epsilon_res.value,
                 r.epsilon_res.derivation);
    if (progress.was_interrupted()) return CancelledError("RunFeatures: cancelled");

    // One k-NN pass for normals, their orientation and mean curvature (each asks for the same
    // nearest neighbours of every point).
    const NormalOrientationOptions orientation{.scanner_position = r.cloud.scanner_position};
    clock.Begin("neighbors");
    std::optional<NeighborTable> neighbors;
    {
      const std::size_t k = std::max({static_cast<std::size_t>(options.normal_k_neighbors),
                                      static_cast<std::size_t>(options.curvature_k_neighbors),
                                      static_cast<std::size_t>(orientation.k_neighbors) + 1});
      SYMSCAN_ASSIGN_OR_RETURN(auto table, NeighborTable::Build(*tree, k, progress));
      neighbors.emplace(std::move(table));
    }
    clock.End();
    if (!r.cloud.has_normals() || options.normals == NormalsMode::kEstimate) {
      clock.Begin("normals");
      SYMSCAN_ASSIGN_OR_RETURN(auto normals, EstimateNormals(r.cloud, *neighbors,
                                                             {.k_neighbors = options.normal_k_neighbors,
                                                              .sigma = options.normal_sigma_spacings * r.sampling.spacing},
                                                             progress));
      clock.End();
      clock.Begin("orient_normals");
      SYMSCAN_ASSIGN_OR_RETURN(r.cloud.normals, OrientNormals(r.cloud, *neighbors, std::move(normals), orientation, progress));
      r.normals_estimated = true;
      clock.End();
    }
    if (options.mls_projection) {
      clock.Begin("mls_projection");
      SYMSCAN_ASSIGN_OR_RETURN(r.cloud, MlsProject(r.cloud, *tree, {.sigma = 2.0 * r.sampling.spacing}, progress));
      tree = std::make_unique<KdTree>(r.cloud.positions);
      neighbors.reset();  // the points moved
      clock.End();
    }
    clock.Begin("mean_curvature");
    const MeanCurvatureOptions curvature{.k_neighbors = options.curvature_k_neighbors,
                                         .sigma = options.normal_sigma_spacings * r.sampling.spacing};
    if (neighbors) {
      SYMSCAN_ASSIGN_OR_RETURN(r.mean_curvature, EstimateMeanCurvature(r.cloud, *neighbors, curvature, progress));
    } else {
      SYMSCAN_ASSIGN_OR_RETURN(r.mean_curvature, EstimateMeanCurvature(r.cloud, *tree, curvature, progress));
    }
    neighbors.reset();
    clock.End();

    // Lines are extracted on band-limited normals (thesis 3.1.1); the output keeps the
    // unsmoothed ones.
    auto extract_lines = [&](bool noisy) -> Status {
      const std::string suffix = noisy ? "_noisy" : "";
      MlsLineOptions lo = options.lines;
      double smoothing = options.normal_smoothing;
      int smoothing_neighbors = options.normal_smoothing_neighbors;
      // Bilateral smoothing needs normals that scatter well within its angle on one surface; on a
      // noisy scan they do not (NoisyFeatureOptions::normal_smoothing_max_angle).
      const bool noisy_scan = r.sampling.noise > options.noisy.above_noise_res * r.epsilon_res.value;
      const double smoothing_max_angle = noisy_scan ? options.noisy.normal_smoothing_max_angle : options.normal_smoothing_max_angle;
      if (noisy) {
        smoothing = options.noisy.normal_smoothing;
        smoothing_neighbors = options.noisy.smoothing_neighbors;
        lo.max_slippage_ratio = options.noisy.max_slippage_ratio;
        lo.straight_curvature = options.noisy.straight_curvature;
        lo.normal_flip_cos = options.noisy.normal_flip_cos;
      }
      clock.Begin("smooth_normals" + suffix);
      PointCloud smoothed;
      smoothed.origin = r.cloud.origin;
      smoothed.positions = r.cloud.positions;
      SYMSCAN_ASSIGN_OR_RETURN(smoothed.normals,
                               SmoothNormals(r.cloud, *tree, {.sigma = smoothing * r.epsilon_res.value, .max_neighbors = smoothing_neighbors,
                                                             .max_angle_deg = smoothing_max_angle}, progress));
      clock.End();
      clock.Begin("line_features" + suffix);
      lo.epsilon_feat = r.epsilon_feat;
      lo.seed = options.seed;
      SYMSCAN_ASSIGN_OR_RETURN(r.line_stats, ExtractMlsLineFeatures(smoothed, *tree, lo, progress));
      r.lines = std::move(r.line_stats.samples);
      r.line_stats.samples.clear();
      clock.End();
      return Status::Ok();
    };
    auto graph_options = [&] {
      FeatureGraphOptions go = options.graph;
      go.distance_tolerance = options.graph_distance_tolerance * r.epsilon_res.value;
      go.curvature_tolerance = 0.1 / r.epsilon_feat;
      go.straight_model_curvature = options.straight_model_curvature / r.epsilon_feat;
      go.max_cluster_gap = options.cluster_gap * r.epsilon_feat;
      return go;
    };
    auto graph_and_bases = [&](const std::string& suffix) -> Status {
      clock.Begin("feature_graph" + suffix);
      SYMSCAN_ASSIGN_OR_RETURN(r.graph, BuildFeatureGraph(r.lines, graph_options(), progress));
      clock.End();
      clock.Begin("bases" + suffix);
      BaseOptions bo = options.bases;
      if (!bo.max_pair_distance) bo.max_pair_distance = options.base_pair_distance * r.epsilon_feat;
      if (!bo.far_pair_distance) bo.far_pair_distance = 2 * *bo.max_pair_distance;
      SYMSCAN_ASSIGN_OR_RETURN(r.bases, ExtractBases(r.lines, r.graph, bo));
      clock.End();
      return Status::Ok();
    };
    if (r.from_mesh && options.mesh_lines == MeshLinesMode::kExact) {
      clock.Begin("mesh_feature_lines");
      MeshFeatureLineOptions mo = options.mesh_feature_lines;
      mo.spacing = 0.5 * r.epsilon_feat;
      SYMSCAN_ASSIGN_OR_RETURN(r.mesh_line_stats, ExtractMeshFeatureLines(*input.mesh, mo, progress));
      r.lines = std::move(r.mesh_line_stats.samples);
      r.mesh_line_stats.samples.clear();
      clock.End();
      SYMSCAN_RETURN_IF_ERROR(graph_and_bases(""));
    } else {
      // Thesis settings first; a noisy scan whose lines came out in pieces (fewer than 2 samples
      // per cluster) is extracted again with FeaturesOptions::noisy. On a noisy scan a probe
      // decides that first where it can (NoisyFeatureOptions::probe_fraction).
      const bool noisy = r.sampling.noise > options.noisy.above_noise_res * r.epsilon_res.value;
      if (noisy && options.noisy.probe_fraction < 1) {
        clock.Begin("line_probe");
        LineProbeOptions po{.block_feat = options.noisy.probe_block_feat, .fraction = options.noisy.probe_fraction,
                            .smoothing_sigma = options.normal_smoothing * r.epsilon_res.value,
                            .smoothing_neighbors = options.normal_smoothing_neighbors,
                            .smoothing_max_angle = options.noisy.normal_smoothing_max_angle, .lines = options.lines,
                            .graph = graph_options(), .seed = options.seed};
        po.lines.epsilon_feat = r.epsilon_feat;
        po.lines.seed = options.seed;
        SYMSCAN_ASSIGN_OR_RETURN(r.line_probe, ProbeLineFragmentation(r.cloud, po, progress));
        clock.End();
        r.line_probed = r.line_probe.samples >= options.noisy.probe_min_samples;
        const bool pieces = r.line_probe.samples < 2 * r.line_probe.clusters;
        spdlog::info("features: noise {:.3g} is {:.2f} eps_res; probe of {} points: {} line samples in {} clusters{}",
                     r.sampling.noise, r.sampling.noise / r.epsilon_res.value, r.line_probe.probed_points,
                     r.line_probe.samples, r.line_probe.clusters,
                     !r.line_probed ? " (too few to decide: the default extraction decides)"
                                    : (pieces ? ": the lines would come out in pieces, extracting them with the noisy-scan settings"
                                              : ": the lines hold together"));
        r.noise_adapted = r.line_probed && pieces;
      }
      if (r.noise_adapted) {
        SYMSCAN_RETURN_IF_ERROR(extract_lines(true));
        SYMSCAN_RETURN_IF_ERROR(graph_and_bases("_noisy"));
      } else {
        SYMSCAN_RETURN_IF_ERROR(extract_lines(false));
        SYMSCAN_RETURN_IF_ERROR(graph_and_bases(""));
      }
      const bool fragmented = r.lines.size() < 2 * r.graph.clusters.size();
      if (noisy && fragmented && !r.noise_adapted) {
        spdlog::info("features: noise {:.3g} is {:.2f} eps_res and the lines are in pieces ({} samples in {} clusters, {} bases): "
                     "extracting them again with the noisy-scan settings",
                     r.sampling.noise, r.sampling.noise / r.epsilon_res.value, r.lines.size(), r.graph.clusters.size(), r.bases.size());
        r.noise_adapted = true;
        SYMSCAN_RETURN_IF_ERROR(extract_lines(true));
        SYMSCAN_RETURN_IF_ERROR(graph_and_bases("_noisy"));
      }
      SYMSCAN_RETURN_IF_ERROR(FineFallback(r, options, [&] {
        SYMSCAN_RETURN_IF_ERROR(extract_lines(r.noise_adapted));
        return graph_and_bases("_fine");
      }));
    }
  } catch (const std::bad_alloc&) {
    return ResourceExhaustedError("RunFeatures: out of memory");
  } catch (const std::exception& e) {
    return InternalError(std::string("RunFeatures: ") + e.what());
  }
  r.peak_memory_mb = PeakMemoryMb();
  r.warnings = FeatureWarnings(r);
  for (const std::string& w : r.warnings) spdlog::warn("features: {}", w);
  return r;
}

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
  ThreadLimit(options.threads).Run([&] { out.emplace(RunFeaturesCapped(std::move(input), options, progress)); });
  return std::move(*out);
}

}  // namespace symscan
