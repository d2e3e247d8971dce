// RunFeatures: the feature stage of symscan, from a read scan to line features, the feature
// graph and bases (thesis 3.1 preprocessing, 4.2 feature extraction, 5.2.1 mesh lines).
//
// Stages: mesh sampling (meshes only) -> k-d tree -> spacing/noise estimate -> epsilon_res
// -> normals (estimated unless the file has them) -> orientation -> optional MLS projection
// -> mean curvature -> MLS line features (or exact mesh lines) -> feature graph -> bases.
// Length parameters derive from epsilon_res as in thesis 4.7.5 (eps_feat = 5 eps_res).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/analysis/mesh_feature_lines.h"
#include "engine/analysis/border_line_features.h"
#include "engine/analysis/mls_line_features.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/io/scan_data.h"
#include "engine/matching/bases.h"
#include "engine/matching/feature_graph.h"
#include "engine/pipeline/line_fragmentation_probe.h"
#include "engine/preprocess/estimate_sampling.h"
#include "engine/preprocess/sample_mesh.h"

namespace symscan {

enum class NormalsMode {
  kAuto,      // use the file's normals when present, else estimate
  kEstimate,  // always estimate (PCA, Gaussian weights)
};

enum class MeshLinesMode {
  kExact,     // meshes: crease/border/intersection lines from the triangles (thesis 5.2.1)
  kMls,       // meshes: MLS line features on the sampled points, as for scans
};

// Fewer bases than this give the RanSaC loops too little to match; a scan with recurring
// elements gives far more (FeaturesResult::warnings).
inline constexpr std::size_t kFewBases = 8;
// Noise above this fraction of eps_res fragments MLS feature lines on thin features (window
// reveals 2 eps_feat deep; docs/stages/feature-lines.md).
inline constexpr double kHighNoiseRes = 0.3;

// Beyond the thesis: line extraction on noisy scans. Noise adds a floor to every slippage
// eigenvalue (a window reveal's edge then looks slippable in two directions), spurious line
// curvature, and random signs to the normals averaged across a 90 deg crease. Where the
// estimated noise exceeds `above_noise_res` x eps_res and the default settings' lines come out
// in pieces (fewer than 2 samples per cluster), the lines are extracted again with these. Scans whose lines hold together keep the
// defaults, which suit them better (docs/stages/feature-lines.md).
struct NoisyFeatureOptions {
  double above_noise_res = kHighNoiseRes;  // > 0; a large value turns it off
  double normal_smoothing = 5.0;       // replaces FeaturesOptions::normal_smoothing; (0, 20]
  int smoothing_neighbors = 96;        // replaces normal_smoothing_neighbors; [4, 1000]
  // Replaces normal_smoothing_max_angle on every extraction of a scan noisier than
  // above_noise_res (the probe's too): there the normals of one surface scatter by tens of
  // degrees and a bilateral cut drops the neighbours that average the noise out. (0, 90].
  double normal_smoothing_max_angle = 90;
  double max_slippage_ratio = 0.85;    // replaces lines.max_slippage_ratio; (0, 1]
  double straight_curvature = 0.45;    // replaces lines.straight_curvature; >= 0
  double normal_flip_cos = -0.7;       // replaces lines.normal_flip_cos; [-1, 0]
  // Whether the default settings' lines would come out in pieces is first decided on a sample
  // (engine/pipeline/line_fragmentation_probe.h): this share of cubic blocks probe_block_feat x
  // eps_feat wide. When the probe finds at least probe_min_samples line samples, its verdict
  // stands and a noisy scan's lines are extracted once, with these settings; otherwise the
  // default extraction runs on the whole scan and decides. (0, 1]; 1 = no probe.
  double probe_fraction = 0.2;
  double probe_block_feat = 40;        // >= 5
  std::size_t probe_min_samples = 30;
};

struct FeaturesOptions {
  std::optional<double> epsilon_res = std::nullopt;  // --epsilon-res; unset = max(spacing, noise) (estimated)
  SpacingStatistic spacing_statistic = SpacingStatistic::kAuto;  // --spacing auto|median|area-weighted|density
  double epsilon_feat_factor = 5.0;   // eps_feat = factor x eps_res (thesis 4.7.5); [1, 50]
  // Beyond the thesis: eps_res = max(spacing, noise), and thin parts (balusters, slats) read as
  // noise: their curvature inflates the noise estimate. When an estimated eps_res gives fewer
  // than 2 bases and the spacing alone (the same statistic without the noise term) is below
  // this fraction of it, the lines are extracted again at the spacing, which is kept when it
  // gives more bases; the derivation in result.json records it. 0 = off; [0, 1).
  double fine_fallback_ratio = 0.75;
  // Beyond the thesis: a part thinner than about eps_feat (a baluster) fits no crease: the MLS
  // surface spans the whole part. When the lines still give fewer than 2 bases, they are
  // extracted again with eps_feat = this x epsilon_feat_factor x eps_res (at least eps_res),
  // and kept when that gives at least 2 bases. 0 = off; [0, 1).
  double thin_fallback_factor = 0.5;
  NormalsMode normals = NormalsMode::kAuto;
  int normal_k_neighbors = 16;        // PCA neighbourhood (thesis 3.1 uses a Gaussian, sigma below)
  double normal_sigma_spacings = 1.5; // Gaussian sigma in median spacings (thesis 3.1); > 0
  int curvature_k_neighbors = 16;     // per-point mean-curvature fit neighbourhood
  // Gaussian sigma, in eps_res, of the normal smoothing applied before line extraction
  // (thesis 3.1.1 band-limits normals to the analysis scale). (0, 20].
  double normal_smoothing = 3.0;
  int normal_smoothing_neighbors = 32;  // nearest neighbours the smoothing averages; [4, 1000]
  // Neighbours whose normal is further off than this are not averaged (bilateral smoothing,
  // NormalSmoothingOptions::max_angle_deg); noisy scans use noisy.normal_smoothing_max_angle.
  // 90 = plain Gaussian, the default (docs/stages/feature-lines.md gives the measured effects). (0, 90].
  double normal_smoothing_max_angle = 90.0;
  NoisyFeatureOptions noisy = {};
  bool mls_projection = false;        // --mls: quadratic MLS smoothing before line extraction
  MeshLinesMode mesh_lines = MeshLinesMode::kExact;
  int threads = 0;                    // 0 = all cores; caps TBB and OpenMP
  std::uint64_t seed = 1;             // --seed: sampling orders
  SamplingEstimateOptions sampling = {};
  MeshSamplingOptions mesh_sampling = {};
  MlsLineOptions lines = {};               // epsilon_feat and seed are filled in from the above
  // Beyond the thesis: scans also get line samples along the borders of the sampled surface
  // (ExtractBorderLineFeatures), where thin parts seen from one side end; meshes have their
  // exact border lines instead. Off by default: measured on the tuning set they add as many
  // wrong symmetries as right ones (docs/stages/feature-lines.md). --border-lines.
  bool border_lines = false;
  BorderLineOptions border = {};           // epsilon_res, epsilon_feat and seed are filled in
  FeatureGraphOptions graph = {};          // tolerances are filled in from eps_res / eps_feat
  // Same-arc distance tolerance in eps_res (thesis 4.7.5 uses 1; 2 tolerates scanner noise
  // in the line positions). (0, 10].
  double graph_distance_tolerance = 2.0;
  BaseOptions bases = {};
  // Clustering compares samples flatter than this / eps_feat as straight lines (see
  // FeatureGraphOptions::straight_model_curvature; 0 = off). >= 0.
  double straight_model_curvature = 0.0;
  double cluster_gap = 0;             // line clusters break at gaps wider than this x eps_feat (0 = never); >= 0
  double base_pair_distance = 6.0;    // bases pair lines at most this many eps_feat apart; > 0
  // The same for a mesh's exact lines: only lines that meet at a corner (the lines are sampled
  // every eps_feat / 2 from their ends), and no far partners. > 0.
  double exact_base_pair_distance = 1.0;
  MeshFeatureLineOptions mesh_feature_lines = {};  // spacing is filled in (eps_feat / 2)
  Status Validate() const;
};

struct StageTiming {
  std::string stage;
  double seconds = 0;
};

struct FeaturesResult {
  PointCloud cloud;                   // the processed cloud (normals always present), spatially sorted
  std::vector<std::uint32_t> input_index;  // input_index[i] = index in the input of cloud point i
  // Scans: per point of the input (before the Z-order), its record index in the file when the
  // reader dropped records (ScanData::source_index); empty otherwise.
  std::vector<std::uint64_t> source_index;
  // Scans from LAS: per point of the input (before the Z-order), its classification; empty otherwise.
  std::vector<std::uint8_t> classification;
  std::vector<float> mean_curvature;  // per point of `cloud`
  bool from_mesh = false;
  // Meshes: per point of `cloud`, the connected piece of the mesh its sample lies on (MeshParts);
  // empty for scans. The segment stage splits segments where pieces meet.
  std::vector<std::int32_t> point_part;
  bool exact_lines = false;           // `lines` are the mesh's exact lines (MeshLinesMode::kExact)
  SamplingEstimate sampling;
  EpsilonResChoice epsilon_res;
  double epsilon_feat = 0;
  bool normals_estimated = false;
  bool noise_adapted = false;         // lines extracted with FeaturesOptions::noisy
  LineProbeResult line_probe;         // the fragmentation probe on a noisy scan (if it ran)
  bool line_probed = false;           // the probe found enough samples to decide
  std::vector<LineSample> lines;
  MlsLineResult line_stats;           // samples moved into `lines`
  BorderLineResult border_stats;      // samples appended to `lines` (scans with border_lines)
  MeshFeatureLineResult mesh_line_stats;
  FeatureGraph graph;
  std::vector<Base> bases;
  BaseOptions bases_used;             // the base settings `bases` were extracted with (distances resolved)
  std::vector<StageTiming> timings;
  double peak_memory_mb = 0;
  // What a user should know about these features before trusting a detection on them (too few
  // bases, and why); logged, and written to stats.json and result.json as "warnings".
  std::vector<std::string> warnings;
};


// The warnings for a features result (FeaturesResult::warnings).
std::vector<std::string> FeatureWarnings(const FeaturesResult& r);

StatusOr<FeaturesResult> RunFeatures(ScanData input, const FeaturesOptions& options, Progress& progress = NullProgress());

}  // namespace symscan
