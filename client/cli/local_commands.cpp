#include "client/cli/local_commands.h"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "client/cli/engine_options.h"
#include "client/cli/exit_codes.h"
#include "client/cli/progress_printer.h"
#include "engine/core/point_cloud.h"
#include "engine/core/threading.h"
#include "engine/io/json.h"
#include "engine/io/las_reader.h"
#include "engine/io/las_writer.h"
#include "engine/io/ply_writer.h"
#include "engine/io/png_writer.h"
#include "engine/io/read_scan.h"
#include "engine/visualize/render_points.h"
#include "engine/pipeline/features_output.h"
#include "engine/pipeline/detect_output.h"
#include "engine/pipeline/features_pipeline.h"
#include "engine/grammar/apply_shape_operation.h"
#include "engine/grammar/check_r_similarity.h"
#include "engine/grammar/random_variation.h"
#include "engine/grammar/resize_grid.h"
#include "engine/io/atomic_file.h"
#include "engine/io/mesh_ply_writer.h"
#include "engine/pipeline/grammar_output.h"
#include "engine/pipeline/grammar_pipeline.h"
#include "engine/pipeline/nothing_found.h"
#include "engine/pipeline/run_job.h"
#include "engine/keypoints/slippage_keypoints.h"
#include "engine/preprocess/sample_mesh.h"

namespace symscan::cli {

int ExitCodeFor(const Status& s, bool from_input) {
  switch (s.code()) {
    case StatusCode::kOk: return kExitOk;
    case StatusCode::kCancelled: return kExitCancelled;
    case StatusCode::kResourceExhausted: return kExitResources;
    case StatusCode::kNotFound: case StatusCode::kDataLoss: case StatusCode::kUnimplemented: return kExitBadInput;
    case StatusCode::kInvalidArgument: return from_input ? kExitBadInput : kExitUsage;
    default: return kExitFailure;
  }
}

namespace {

Progress* g_progress = nullptr;
extern "C" void OnSignal(int) {
  if (g_progress != nullptr) g_progress->RequestStop();
}

int Fail(const Status& s, bool from_input) {
  std::fprintf(stderr, "symscan: %s\n", s.ToString().c_str());
  return ExitCodeFor(s, from_input);
}

// Progress on stderr plus SIGINT/SIGTERM -> stop, for one long-running command.
struct CommandProgress {
  explicit CommandProgress(bool quiet)
      : progress([this, quiet](const std::string& stage, int pct) {
          if (!quiet) printer(stage, pct);
        }) {
    g_progress = &progress;
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
  }
  ~CommandProgress() { g_progress = nullptr; }
  ProgressPrinter printer;
  Progress progress;
};

// `features` and `detect`: one job on a local file.
struct JobCommand {
  std::string input, out;
  JobSpec spec;
  bool quiet = false;
  std::string log_level = "info";
  std::optional<std::string> labels_las;  // detect only
};

void AddJobCommandOptions(CLI::App& c, JobCommand& a) {
  c.add_option("input", a.input, "the scan or mesh (PLY, PCD, XYZ, LAS, OBJ, OFF, STL)")->required();
  c.add_option("--out", a.out, "the output directory")->required();
  AddChoiceOption(c, "--output-frame", {"input", "local"}, a.spec.output_frame == OutputFrame::kLocal ? 1 : 0,
                  [&a](std::size_t i) { a.spec.output_frame = i == 1 ? OutputFrame::kLocal : OutputFrame::kInput; },
                  "input: absolute double positions, transforms in input coordinates; local: float32 relative to input.origin");
  c.add_flag("--quiet", a.quiet, "no progress output");
  c.add_option("--log-level", a.log_level, "log level; debug explains each detection round")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}))
      ->capture_default_str();
}

// The spec is checked before any work (the engine checks it again when the job starts).
int RunJobCommand(const JobCommand& a, JobOutcome& outcome) {
  spdlog::set_level(spdlog::level::from_str(a.log_level));
  CommandProgress cp(a.quiet);
  auto run = RunJob(a.input, a.spec, a.out, cp.progress);
  cp.printer.Finish();
  if (!run.ok()) return Fail(run.status(), true);
  outcome = std::move(*run);
  return kExitOk;
}

int RunFeaturesCommand(const JobCommand& a) {
  if (Status s = a.spec.Validate(); !s.ok()) return Fail(s, false);
  JobOutcome outcome;
  if (int code = RunJobCommand(a, outcome); code != kExitOk) return code;
  const FeaturesResult& r = *outcome.features;
  std::fprintf(stderr, "symscan: %zu points, epsilon_res %.6g (%s), %zu line samples, %zu clusters, %zu bases -> %s\n",
               r.cloud.size(), r.epsilon_res.value, r.epsilon_res.derivation.c_str(), r.lines.size(),
               r.graph.clusters.size(), r.bases.size(), a.out.c_str());
  return kExitOk;
}


// --labels-las: a LAS 1.4 copy of the LAS input with symmetry and instance as Extra Bytes.
Status WriteLabelsLas(const std::string& input, const JobOutcome& outcome, const std::string& path) {
  if (outcome.info.format.rfind("las/", 0) != 0)
    return InvalidArgumentError("--labels-las needs a LAS input; " + input + " is " + outcome.info.format);
  std::ifstream in(input, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) return InternalError("cannot read " + input + " again for --labels-las");
  const std::size_t records = outcome.info.input_points + outcome.info.dropped_non_finite;
  SYMSCAN_ASSIGN_OR_RETURN(auto symmetry, LabelsPerRecord(*outcome.detect, records, false));
  SYMSCAN_ASSIGN_OR_RETURN(auto instance, LabelsPerRecord(*outcome.detect, records, true));
  return WriteLasWithLabels(path, bytes,
                            {{.name = "symmetry", .description = "symscan symmetry id, -1 none", .values = std::move(symmetry)},
                             {.name = "instance", .description = "symscan instance id, -1 none", .values = std::move(instance)}});
}


int RunDetectCommand(const JobCommand& a) {
  if (Status s = a.spec.Validate(); !s.ok()) return Fail(s, false);
  if (a.labels_las) {
    if (a.labels_las->empty()) return Fail(InvalidArgumentError("--labels-las needs a file name"), false);
    // Checked before the work: the input must be a LAS file.
    std::ifstream probe(a.input, std::ios::binary);
    char magic[4] = {};
    probe.read(magic, 4);
    if (std::string(magic, 4) != "LASF")
      return Fail(InvalidArgumentError("--labels-las needs a LAS input; " + a.input + " is not one"), false);
  }
  JobOutcome outcome;
  if (int code = RunJobCommand(a, outcome); code != kExitOk) return code;
  const DetectResult& r = *outcome.detect;
  std::size_t instances = 0;
  for (const auto& s : r.detection.symmetries) instances += s.instances.size();
  std::fprintf(stderr, "symscan: %zu points, %zu symmetries, %zu instances, %zu relations -> %s\n", r.features.cloud.size(),
               r.detection.symmetries.size(), instances, r.detection.relations.size(), a.out.c_str());
  if (const std::string why = NothingFoundReason(r, a.spec.detect); !why.empty()) std::fprintf(stderr, "symscan: nothing found: %s\n", why.c_str());
  if (a.labels_las) {
    if (Status s = WriteLabelsLas(a.input, outcome, *a.labels_las); !s.ok()) return Fail(s, true);
    std::fprintf(stderr, "symscan: labels -> %s\n", a.labels_las->c_str());
  }
  return kExitOk;
}

// `symscan grammar`: chapter 5 on a mesh.
struct GrammarCommand {
  std::string input, out;
  JobSpec spec;                 // read options and the detection's settings
  GrammarJobOptions grammar;
  std::optional<double> r;
  bool quiet = false;
  std::string log_level = "info";
};

int RunGrammarCommand(GrammarCommand& a) {
  spdlog::set_level(spdlog::level::from_str(a.log_level));
  a.grammar.detect = a.spec.detect;
  a.grammar.r = a.r;
  a.grammar.grammar.seed = a.spec.detect.features.seed;
  if (Status s = a.spec.read.Validate(); !s.ok()) return Fail(s, false);
  if (Status s = a.grammar.Validate(); !s.ok()) return Fail(s, false);
  // The output directory is checked before hours of work.
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (ec) return Fail(InvalidArgumentError("cannot create the output directory " + a.out + ": " + ec.message()), false);
  CommandProgress cp(a.quiet);
  auto scan = ReadScan(a.input, a.spec.read);
  if (!scan.ok()) return Fail(scan.status(), true);
  auto run = RunGrammar(std::move(*scan), a.grammar, cp.progress);
  if (!run.ok()) {
    cp.printer.Finish();
    return Fail(run.status(), true);
  }
  const GrammarOutputInfo info{.input_file = a.input};
  Status written;
  ThreadLimit(a.spec.detect.features.threads).Run([&] { written = WriteGrammarOutput(*run, a.out, info, cp.progress); });
  cp.printer.Finish();
  if (!written.ok()) return Fail(written, false);
  const ShapeGrammar& g = run->grammar;
  std::fprintf(stderr, "symscan: r %.6g, %zu voxels, %zu transformations, %zu docking sites, %zu non-terminals, %zu rules, %zu grids -> %s\n",
               run->r, run->voxels.voxels, g.transformations.size(), g.sites.size(), g.nonterminals.size(),
               g.rules.size(), g.grids.size(), a.out.c_str());
  if (!g.empty_reason.empty()) std::fprintf(stderr, "symscan: empty grammar: %s\n", g.empty_reason.c_str());
  return kExitOk;
}

// `symscan keypoints INPUT --out DIR`: multi-scale slippage keypoints (thesis 3.1).
struct KeypointsCommand {
  std::string input, out;
  SlippageKeypointOptions options;
  ReadOptions read;
  int threads = 0;
  bool quiet = false;
};

int RunKeypointsCommand(const KeypointsCommand& a) {
  if (Status s = a.options.Validate(); !s.ok()) return Fail(s, false);
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (ec) return Fail(InvalidArgumentError("cannot create the output directory " + a.out + ": " + ec.message()), false);
  CommandProgress cp(a.quiet);
  auto scan = ReadScan(a.input, a.read);
  if (!scan.ok()) return Fail(scan.status(), true);
  PointCloud cloud = std::move(scan->cloud);
  StatusOr<KeypointResult> r = InternalError("not run");
  Status sampled = Status::Ok();
  ThreadLimit(a.threads).Run([&] {
    if (scan->mesh && !scan->mesh->faces.empty()) {
      // A mesh: its Poisson-disc samples with the triangles' normals (thesis 3.1).
      MeshSamplingOptions mo;
      mo.seed = a.options.seed;
      auto s = SampleMesh(*scan->mesh, mo, cp.progress);
      if (!s.ok()) {
        sampled = s.status();
        return;
      }
      cloud = std::move(s->cloud);
    }
    r = DetectSlippageKeypoints(cloud, a.options, cp.progress);
  });
  if (!sampled.ok()) return Fail(sampled, true);
  cp.printer.Finish();
  if (!r.ok()) return Fail(r.status(), r.status().code() == StatusCode::kInvalidArgument);
  PointCloud points;
  points.origin = cloud.origin;
  std::vector<float> scale, response;
  for (const Keypoint& k : r->keypoints) {
    points.positions.push_back(k.position);
    points.normals.push_back(k.normal);
    scale.push_back(k.scale);
    response.push_back(k.response);
  }
  const std::string ply = a.out + "/keypoints.ply";
  if (Status s = WritePly(ply, points, {{"scale", scale}, {"response", response}}); !s.ok()) return Fail(s, false);
  nlohmann::ordered_json j;
  j["format"] = "symscan.keypoints/1";
  j["input"] = a.input;
  j["points"] = cloud.size();
  j["origin"] = {cloud.origin.x(), cloud.origin.y(), cloud.origin.z()};
  j["spacing"] = r->spacing;
  j["sigmas"] = r->sigmas;
  j["level_points"] = r->level_points;
  j["keypoints"] = r->keypoints.size();
  j["candidates"] = r->candidates;
  j["dropped"] = {{"diverging", r->dropped_diverging}, {"weak", r->dropped_weak}, {"flat", r->dropped_flat},
                  {"doublets", r->dropped_doublets}};
  j["max_response"] = r->max_response;
  j["why_none"] = r->why_none;
  j["options"] = {{"sigma0_spacings", a.options.sigma0_spacings}, {"scale_factor", a.options.scale_factor},
                  {"scales", a.options.scales}, {"normal_smoothing", a.options.normal_smoothing},
                  {"smoothing_max_angle_deg", a.options.smoothing_max_angle_deg}, {"min_response", a.options.min_response},
                  {"h_min", a.options.h_min}, {"seed", a.options.seed}};
  if (Status s = WriteFileAtomically(a.out + "/keypoints.json", j.dump(2) + "\n", "symscan keypoints"); !s.ok()) return Fail(s, false);
  std::fprintf(stderr, "symscan: %zu keypoints (spacing %.6g, sigma %.6g..%.6g) -> %s\n", r->keypoints.size(), r->spacing,
               r->sigmas.front(), r->sigmas.back(), ply.c_str());
  if (r->keypoints.empty()) std::fprintf(stderr, "symscan: no keypoints: %s\n", r->why_none.c_str());
  return kExitOk;
}

void AddKeypointsCommand(CLI::App& app, int& exit_code) {
  CLI::App* c = app.add_subcommand("keypoints", "multi-scale slippage keypoints (keypoints.ply: x y z scale response nx ny nz)");
  auto a = std::make_shared<KeypointsCommand>();
  c->add_option("input", a->input, "the scan or mesh")->required();
  c->add_option("--out", a->out, "the output directory")->required();
  c->add_option("--sigma0", a->options.sigma0_spacings, "the finest scale in sample spacings")->capture_default_str();
  c->add_option("--scale-factor", a->options.scale_factor, "F: each scale is F times the last")->capture_default_str();
  c->add_option("--scales", a->options.scales, "number of scales")->capture_default_str();
  c->add_option("--normal-smoothing", a->options.normal_smoothing, "normal smoothing sigma / scale sigma")->capture_default_str();
  c->add_option("--smoothing-max-angle", a->options.smoothing_max_angle_deg,
                "neighbours' normals further off (degrees) are not averaged; 90 = plain Gaussian")
      ->capture_default_str();
  c->add_option("--min-response", a->options.min_response, "lambda_min / lambda_max a keypoint needs")->capture_default_str();
  c->add_option("--h-min", a->options.h_min, "curvature of the response a keypoint needs (H_min)")->capture_default_str();
  c->add_option("--seed", a->options.seed, "subsampling seed")->capture_default_str();
  c->add_option("--threads", a->threads, "threads; 0 = all")->capture_default_str();
  c->add_flag("--quiet", a->quiet, "no progress output");
  c->callback([a, &exit_code] { exit_code = RunKeypointsCommand(*a); });
}

// `symscan check-similar EXEMPLAR SHAPE`: the r-similarity checker (thesis 5.1.1).
struct CheckSimilarCommand {
  std::string exemplar, shape;
  std::optional<double> r;
  std::optional<std::string> failed;
  RSimilarityOptions options;
  int threads = 0;
  ReadOptions read;
};

StatusOr<TriangleMesh> ReadMesh(const std::string& path, const ReadOptions& read) {
  SYMSCAN_ASSIGN_OR_RETURN(ScanData scan, ReadScan(path, read));
  if (!scan.mesh || scan.mesh->faces.empty())
    return FailedPreconditionError(path + " is a point cloud; check-similar compares triangle meshes");
  return std::move(*scan.mesh);
}

int RunCheckSimilarCommand(CheckSimilarCommand& a) {
  if (Status s = a.read.Validate(); !s.ok()) return Fail(s, false);
  if (a.r && !(*a.r > 0 && std::isfinite(*a.r))) return Fail(InvalidArgumentError("--r must be finite and > 0"), false);
  auto exemplar = ReadMesh(a.exemplar, a.read);
  if (!exemplar.ok()) return Fail(exemplar.status(), true);
  auto shape = ReadMesh(a.shape, a.read);
  if (!shape.ok()) return Fail(shape.status(), true);
  a.options.r = a.r ? *a.r : DefaultSimilarityRadius(*exemplar);
  if (Status s = a.options.Validate(); !s.ok()) return Fail(s, false);
  Progress progress;
  StatusOr<RSimilarityReport> report = InternalError("not run");
  ThreadLimit(a.threads).Run([&] {
    auto e = MeshVoxelGeometry::Build(*exemplar, {.voxel_size = a.options.r / 4}, progress);
    auto s = MeshVoxelGeometry::Build(*shape, {.voxel_size = a.options.r / 4}, progress);
    if (!e.ok()) report = e.status();
    else if (!s.ok()) report = s.status();
    else report = CheckRSimilarity(*e, *s, a.options, progress);
  });
  if (!report.ok()) return Fail(report.status(), true);
  std::printf("%.6f\n", report->share);
  std::fprintf(stderr, "symscan: r = %.6g: %zu of %zu sampled neighbourhoods of %s appear in %s\n", a.options.r,
               report->passed, report->samples, a.shape.c_str(), a.exemplar.c_str());
  if (a.failed && !report->failed_points.empty()) {
    PointCloud failed;
    failed.origin = shape->origin;
    for (const Eigen::Vector3d& p : report->failed_points) failed.positions.push_back(p.cast<float>());
    if (Status s = WritePly(*a.failed, failed, {}, {.absolute = true}); !s.ok()) return Fail(s, false);
    std::fprintf(stderr, "symscan: %zu failing points -> %s\n", report->failed_points.size(), a.failed->c_str());
  }
  return report->passed == report->samples ? kExitOk : kExitFailure;
}

// `symscan apply DIR --site ID --out FILE.ply`: one shape operation of a grammar's docking site
// on its exemplar. The grammar's docking sites are found again from grammar.json's r and
// transformations on the exemplar it names (the chapter 4 detection is not rerun), and the
// product is checked for r-similarity.
struct ApplyCommand {
  std::string dir, out;
  int site = -1;
  int threads = 0;
};

StatusOr<nlohmann::json> ReadGrammarJson(const std::string& dir) {
  std::ifstream in(dir + "/grammar.json");
  if (!in) return NotFoundError("no grammar.json in " + dir + " (write one with symscan grammar)");
  nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || j.value("format", "") != "symscan.grammar/1")
    return DataLossError(dir + "/grammar.json is not a symscan.grammar/1 file");
  return j;
}

// A grammar directory read back: the exemplar it names, its voxel geometry, and its docking
// sites found again from grammar.json's r and transformations (the chapter 4 detection is not
// rerun).
struct LoadedGrammar {
  TriangleMesh exemplar;
  std::optional<MeshVoxelGeometry> geometry;
  ShapeGrammar grammar;
  double r = 0, epsilon_s = 0;
};

StatusOr<LoadedGrammar> LoadGrammar(const std::string& dir) {
  SYMSCAN_ASSIGN_OR_RETURN(const nlohmann::json j, ReadGrammarJson(dir));
  LoadedGrammar out;
  std::vector<RigidTransform> transformations;
  try {
    const std::string input = j["input"]["file"].get<std::string>();
    out.r = j["input"]["r"].get<double>();
    out.epsilon_s = j["input"]["epsilon_s"].get<double>();
    SYMSCAN_ASSIGN_OR_RETURN(out.exemplar, ReadMesh(input, {}));
    const auto to_local = RigidTransform::Translation(-out.exemplar.origin);
    const auto to_input = RigidTransform::Translation(out.exemplar.origin);
    for (const auto& t : j["transformations"]) {
      Eigen::Matrix4d m;
      for (int k = 0; k < 16; ++k) m(k / 4, k % 4) = t["matrix"][k].get<double>();
      auto rigid = RigidTransform::FromMatrix(m, 1e-5);
      if (!rigid.ok()) return DataLossError(dir + "/grammar.json transformation: " + rigid.status().message());
      transformations.push_back(to_local * *rigid * to_input);
    }
  } catch (const nlohmann::json::exception& e) {
    return DataLossError(dir + "/grammar.json: " + e.what());
  }
  if (!(out.r > 0) || !(out.epsilon_s > 0)) return DataLossError(dir + "/grammar.json: input.r and input.epsilon_s must be > 0");
  SYMSCAN_ASSIGN_OR_RETURN(MeshVoxelGeometry g, MeshVoxelGeometry::Build(out.exemplar, {.voxel_size = out.epsilon_s}));
  out.geometry.emplace(std::move(g));
  SYMSCAN_ASSIGN_OR_RETURN(out.grammar, ExtractGrammar(*out.geometry, transformations, {.symmetry = {.r = out.r}}));
  return out;
}

// The r-similarity of a product to its grammar's exemplar.
StatusOr<RSimilarityReport> CheckProduct(const LoadedGrammar& g, const TriangleMesh& product, std::size_t samples) {
  SYMSCAN_ASSIGN_OR_RETURN(const MeshVoxelGeometry pg, MeshVoxelGeometry::Build(product, {.voxel_size = g.epsilon_s}));
  return CheckRSimilarity(*g.geometry, pg, {.r = g.r, .max_samples = samples});
}

int RunApplyCommand(const ApplyCommand& a) {
  Status status;
  ThreadLimit(a.threads).Run([&] {
    status = [&]() -> Status {
      SYMSCAN_ASSIGN_OR_RETURN(const LoadedGrammar g, LoadGrammar(a.dir));
      const ShapeGrammar& grammar = g.grammar;
      if (a.site < 0 || a.site >= static_cast<int>(grammar.sites.size()))
        return InvalidArgumentError("--site " + std::to_string(a.site) + ": the grammar has " +
                                    std::to_string(grammar.sites.size()) + " docking sites");
      const GrammarDockingSite& site = grammar.sites[a.site];
      SYMSCAN_ASSIGN_OR_RETURN(const TriangleMesh product, ApplyShapeOperation(g.exemplar, *g.geometry, site,
                                                                               grammar.transformations[site.transformation]));
      SYMSCAN_RETURN_IF_ERROR(WriteMeshPly(a.out, {.mesh = &product}));
      SYMSCAN_ASSIGN_OR_RETURN(const RSimilarityReport check, CheckProduct(g, product, 1000));
      std::fprintf(stderr, "symscan: %s of site %d -> %s (%zu triangles); r-similar on %zu of %zu samples\n",
                   ShapeOperationTypeName(site.type), a.site, a.out.c_str(), product.faces.size(), check.passed,
                   check.samples);
      return Status::Ok();
    }();
  });
  if (!status.ok()) return Fail(status, status.code() != StatusCode::kInvalidArgument);
  return kExitOk;
}

// `symscan vary DIR --count N --seed S --out OUT`: random variations of a grammar's exemplar
// (RandomVariation), OUT/variant_NNN.ply each with OUT/variant_NNN.json (the operations applied
// and the product's r-similarity; docs/output-format.md, "symscan.variant/1").
struct VaryCommand {
  std::string dir, out;
  int count = 5;
  std::uint64_t seed = 1;
  VariationOptions options;
  std::size_t check_samples = 1000;
  int threads = 0;
};

int RunVaryCommand(const VaryCommand& a) {
  if (a.count < 1 || a.count > 100000) return Fail(InvalidArgumentError("--count must be in [1, 100000]"), false);
  if (Status s = a.options.Validate(); !s.ok()) return Fail(s, false);
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (ec) return Fail(InvalidArgumentError("--out " + a.out + ": " + ec.message()), false);
  Status status;
  std::size_t all_pass = 0;
  ThreadLimit(a.threads).Run([&] {
    status = [&]() -> Status {
      SYMSCAN_ASSIGN_OR_RETURN(const LoadedGrammar g, LoadGrammar(a.dir));
      if (g.grammar.sites.empty())
        std::fprintf(stderr, "symscan: the grammar has no docking sites (%s): every variant is the exemplar\n",
                     g.grammar.empty_reason.c_str());
      for (int k = 0; k < a.count; ++k) {
        VariationOptions vo = a.options;
        vo.seed = a.seed * 1000003ull + static_cast<std::uint64_t>(k);
        const auto t0 = std::chrono::steady_clock::now();
        SYMSCAN_ASSIGN_OR_RETURN(const Variation v, RandomVariation(g.exemplar, *g.geometry, g.grammar, vo));
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        char name[32];
        std::snprintf(name, sizeof(name), "variant_%03d", k);
        const std::string base = a.out + "/" + name;
        SYMSCAN_RETURN_IF_ERROR(WriteMeshPly(base + ".ply", {.mesh = &v.mesh}));
        SYMSCAN_ASSIGN_OR_RETURN(const RSimilarityReport check, CheckProduct(g, v.mesh, a.check_samples));
        all_pass += check.passed == check.samples;
        Json j = Json::object();
        j["format"] = "symscan.variant/1";
        j["grammar"] = a.dir + "/grammar.json";
        j["seed"] = vo.seed;
        Json ops = Json::array();
        for (int id : v.sites) {
          const GrammarDockingSite& site = g.grammar.sites[static_cast<std::size_t>(id)];
          ops.push_back({{"site", id}, {"type", ShapeOperationTypeName(site.type)}, {"transformation", site.transformation}});
        }
        j["operations"] = ops;
        j["failed_draws"] = v.failed_draws;
        j["triangles"] = v.mesh.faces.size();
        j["r_similarity"] = {{"r", g.r}, {"samples", check.samples}, {"passed", check.passed}, {"share", check.share}};
        j["seconds"] = seconds;
        SYMSCAN_RETURN_IF_ERROR(WriteTextFile(base + ".json", j.dump(2) + "\n"));
        std::fprintf(stderr, "symscan: %s: %zu operations, r-similar on %zu of %zu samples (%.2f s)\n", name,
                     v.sites.size(), check.passed, check.samples, seconds);
      }
      return Status::Ok();
    }();
  });
  if (!status.ok()) return Fail(status, status.code() != StatusCode::kInvalidArgument);
  std::fprintf(stderr, "symscan: %zu of %d variants r-similar on every sample -> %s\n", all_pass, a.count, a.out.c_str());
  return all_pass == static_cast<std::size_t>(a.count) ? kExitOk : kExitFailure;
}

// `symscan resize DIR --grid ID --counts N --out FILE.ply`: a 1-grid of a grammar resized
// (ResizeOneGrid), and the product checked for r-similarity.
struct ResizeCommand {
  std::string dir, out;
  int grid = -1;
  std::vector<int> counts;
  int threads = 0;
};

int RunResizeCommand(const ResizeCommand& a) {
  Status status;
  bool similar = false;
  ThreadLimit(a.threads).Run([&] {
    status = [&]() -> Status {
      SYMSCAN_ASSIGN_OR_RETURN(const LoadedGrammar g, LoadGrammar(a.dir));
      const auto& grids = g.grammar.grids;
      if (a.grid < 0 || a.grid >= static_cast<int>(grids.size()))
        return InvalidArgumentError("--grid " + std::to_string(a.grid) + ": the grammar has " + std::to_string(grids.size()) +
                                    " grids");
      const GrammarGrid& grid = grids[static_cast<std::size_t>(a.grid)];
      if (a.counts.size() != static_cast<std::size_t>(grid.k))
        return InvalidArgumentError("--counts: grid " + std::to_string(a.grid) + " is a " + std::to_string(grid.k) +
                                    "-grid and needs " + std::to_string(grid.k) + " counts");
      if (grid.k != 1) return UnimplementedError("--grid " + std::to_string(a.grid) + ": only 1-grids can be resized");
      const RigidTransform& generator = g.grammar.transformations[static_cast<std::size_t>(grid.generators[0])];
      GridResizeOptions ro;
      ro.grammar.symmetry.r = g.r;
      ro.voxel_size = g.epsilon_s;
      const auto t0 = std::chrono::steady_clock::now();
      SYMSCAN_ASSIGN_OR_RETURN(const GridResize resized, ResizeOneGrid(g.exemplar, generator, grid.counts[0], a.counts[0], ro));
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      SYMSCAN_RETURN_IF_ERROR(WriteMeshPly(a.out, {.mesh = &resized.mesh}));
      SYMSCAN_ASSIGN_OR_RETURN(const RSimilarityReport check, CheckProduct(g, resized.mesh, 1000));
      similar = check.passed == check.samples;
      std::fprintf(stderr, "symscan: grid %d from %d to %d copies (%d operations, %.2f s) -> %s; r-similar on %zu of %zu samples\n",
                   a.grid, grid.counts[0], a.counts[0], resized.steps, seconds, a.out.c_str(), check.passed, check.samples);
      return Status::Ok();
    }();
  });
  if (!status.ok()) return Fail(status, status.code() != StatusCode::kInvalidArgument && status.code() != StatusCode::kUnimplemented);
  return similar ? kExitOk : kExitFailure;
}

Json Vec3Json(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

// `symscan info --json`: the schema is in docs/output-format.md ("symscan.info/1").
Json InfoJson(const std::string& input, const ScanData& scan) {
  const PointCloud& c = scan.cloud;
  Json j = Json::object();
  j["format"] = "symscan.info/1";
  j["file"] = input;
  j["file_format"] = scan.format;
  j["points"] = c.size();
  j["declared_points"] = scan.declared_points;
  j["dropped_non_finite"] = scan.dropped_non_finite;
  j["origin"] = Vec3Json(c.origin);
  if (!c.empty()) {
    const Bounds b = ComputeBounds(c.positions);
    j["bounds_min"] = Vec3Json(b.min.cast<double>() + c.origin);
    j["bounds_max"] = Vec3Json(b.max.cast<double>() + c.origin);
  }
  j["normals"] = c.has_normals();
  j["intensity"] = c.has_intensity();
  j["colors"] = c.has_colors();
  j["scanner_position"] = c.scanner_position ? Vec3Json(*c.scanner_position + c.origin) : Json();
  if (scan.mesh) {
    Json& m = j["mesh"];
    m = Json::object();
    m["vertices"] = scan.mesh->vertices.size();
    m["triangles"] = scan.mesh->faces.size();
  }
  if (scan.las) {
    const LasInfo& l = *scan.las;
    Json& o = j["las"];
    o = Json::object();
    o["version"] = std::to_string(l.version_major) + "." + std::to_string(l.version_minor);
    o["point_format"] = l.point_format;
    o["record_length"] = l.record_length;
    o["point_fields"] = LasPointFields(l.point_format);
    o["scale"] = Vec3Json(l.scale);
    o["offset"] = Vec3Json(l.offset);
    o["header_min"] = Vec3Json(l.header_min);
    o["header_max"] = Vec3Json(l.header_max);
    o["system_identifier"] = l.system_identifier;
    o["generating_software"] = l.generating_software;
    o["creation_day"] = l.creation_day;
    o["creation_year"] = l.creation_year;
    o["crs"] = l.crs_kind.empty() ? Json() : Json(l.crs_kind);
    if (!l.crs_wkt.empty()) o["crs_wkt"] = l.crs_wkt;
    Json vlrs = Json::array();
    for (const LasVlr& v : l.vlrs) {
      Json jv = Json::object();
      jv["user_id"] = v.user_id;
      jv["record_id"] = v.record_id;
      jv["length"] = v.length;
      jv["description"] = v.description;
      jv["extended"] = v.extended;
      vlrs.push_back(std::move(jv));
    }
    o["vlrs"] = std::move(vlrs);
    Json classes = Json::object();
    for (std::size_t k = 0; k < l.classification_counts.size(); ++k)
      if (l.classification_counts[k] > 0) classes[std::to_string(k)] = l.classification_counts[k];
    o["classification_counts"] = std::move(classes);
    Json returns = Json::object();
    for (std::size_t k = 0; k < l.return_counts.size(); ++k)
      if (l.return_counts[k] > 0) returns[std::to_string(k)] = l.return_counts[k];
    o["return_counts"] = std::move(returns);
  }
  return j;
}

void PrintInfo(const std::string& input, const ScanData& scan) {
  const PointCloud& c = scan.cloud;
  const Bounds b = ComputeBounds(c.positions);
  std::printf("file:            %s\n", input.c_str());
  std::printf("format:          %s\n", scan.format.c_str());
  std::printf("points:          %zu (declared %zu, dropped non-finite %zu)\n", c.size(), scan.declared_points,
              scan.dropped_non_finite);
  std::printf("origin:          %.6f %.6f %.6f\n", c.origin.x(), c.origin.y(), c.origin.z());
  if (!c.empty()) {
    std::printf("bounds (rel.):   [%.6g %.6g %.6g] - [%.6g %.6g %.6g]\n", b.min.x(), b.min.y(), b.min.z(), b.max.x(),
                b.max.y(), b.max.z());
    std::printf("extent:          %.6g x %.6g x %.6g\n", b.extent().x(), b.extent().y(), b.extent().z());
  }
  std::printf("normals:         %s\n", c.has_normals() ? "yes" : "no");
  std::printf("intensity:       %s\n", c.has_intensity() ? "yes" : "no");
  std::printf("colors:          %s\n", c.has_colors() ? "yes" : "no");
  if (c.scanner_position) {
    std::printf("scanner (rel.):  %.6f %.6f %.6f\n", c.scanner_position->x(), c.scanner_position->y(), c.scanner_position->z());
  } else {
    std::printf("scanner:         unknown\n");
  }
  if (scan.mesh) std::printf("mesh:            %zu vertices, %zu triangles\n", scan.mesh->vertices.size(), scan.mesh->faces.size());
  if (!scan.las) return;
  const LasInfo& l = *scan.las;
  std::printf("las version:     %d.%d, point format %d (%d-byte records)\n", l.version_major, l.version_minor, l.point_format,
              l.record_length);
  std::string fields;
  for (const std::string& f : LasPointFields(l.point_format)) fields += (fields.empty() ? "" : " ") + f;
  std::printf("point fields:    %s\n", fields.c_str());
  std::printf("scale:           %.10g %.10g %.10g\n", l.scale.x(), l.scale.y(), l.scale.z());
  std::printf("offset:          %.10g %.10g %.10g\n", l.offset.x(), l.offset.y(), l.offset.z());
  std::printf("header bounds:   [%.10g %.10g %.10g] - [%.10g %.10g %.10g]\n", l.header_min.x(), l.header_min.y(),
              l.header_min.z(), l.header_max.x(), l.header_max.y(), l.header_max.z());
  std::printf("software:        %s (system %s), created day %d of %d\n", l.generating_software.c_str(),
              l.system_identifier.c_str(), l.creation_day, l.creation_year);
  std::printf("crs:             %s\n", l.crs_kind.empty() ? "none" : (l.crs_kind == "wkt" ? ("WKT: " + l.crs_wkt.substr(0, 120)).c_str() : "GeoTIFF keys"));
  for (const LasVlr& v : l.vlrs)
    std::printf("%s            %s %d, %llu bytes: %s\n", v.extended ? "evlr:" : "vlr: ", v.user_id.c_str(), v.record_id,
                static_cast<unsigned long long>(v.length), v.description.c_str());
  std::string classes, returns;
  for (std::size_t k = 0; k < l.classification_counts.size(); ++k)
    if (l.classification_counts[k] > 0)
      classes += (classes.empty() ? "" : ", ") + std::to_string(k) + ": " + std::to_string(l.classification_counts[k]);
  for (std::size_t k = 0; k < l.return_counts.size(); ++k)
    if (l.return_counts[k] > 0) returns += (returns.empty() ? "" : ", ") + std::to_string(k) + ": " + std::to_string(l.return_counts[k]);
  std::printf("classification:  %s\n", classes.c_str());
  std::printf("return number:   %s\n", returns.c_str());
}


struct InfoCommand {
  std::string input;
  ReadOptions read;
  bool json = false;
};

int RunInfoCommand(const InfoCommand& a) {
  if (Status s = a.read.Validate(); !s.ok()) return Fail(s, false);
  auto scan = ReadScan(a.input, a.read);
  if (!scan.ok()) return Fail(scan.status(), true);
  if (a.json) {
    std::fputs(DumpJson(InfoJson(a.input, *scan)).c_str(), stdout);
  } else {
    PrintInfo(a.input, *scan);
  }
  return kExitOk;
}

struct RenderCommand {
  std::vector<std::string> files;  // the base, then the overlays
  std::string out;
  RenderOptions options;
  ReadOptions read;
  std::string color_by;
  std::vector<float> crop;  // xmin,ymin,zmin,xmax,ymax,zmax in the base file's relative frame, or empty
};

const std::vector<std::pair<std::string, RenderView>> kViews = {
    {"front", RenderView::kFront}, {"back", RenderView::kBack}, {"top", RenderView::kTop},
    {"side", RenderView::kSide},   {"iso", RenderView::kIso}};

int RunRenderCommand(const RenderCommand& a) {
  if (Status s = a.options.Validate(); !s.ok()) return Fail(s, false);
  if (Status s = a.read.Validate(); !s.ok()) return Fail(s, false);
  std::vector<RenderLayer> layers;
  Eigen::Vector3d base_origin = Eigen::Vector3d::Zero();
  for (std::size_t li = 0; li < a.files.size(); ++li) {
    const std::string& path = a.files[li];
    ReadOptions opts = a.read;
    opts.keep_extra_properties = true;
    auto scan = ReadScan(path, opts);
    if (!scan.ok()) return Fail(scan.status(), true);
    if (li == 0) base_origin = scan->cloud.origin;
    RenderLayer layer;
    const Eigen::Vector3f shift = (scan->cloud.origin - base_origin).cast<float>();
    layer.positions = std::move(scan->cloud.positions);
    for (auto& p : layer.positions) p += shift;
    // Overlays are coloured by their cluster/label property; the base by --color-by or RGB.
    const std::string prop = li == 0 ? a.color_by : "cluster";
    const std::vector<float>* labels = nullptr;
    // Our outputs prefix their scalars with scalar_ (docs/output-format.md); both names match.
    const auto is = [](const std::string& name, const std::string& p) { return !p.empty() && (name == p || name == "scalar_" + p); };
    for (const auto& [name, values] : scan->extra_properties)
      if (is(name, prop) || (li > 0 && (is(name, "symmetry") || is(name, "label")))) labels = &values;
    if (labels != nullptr) {
      layer.colors.reserve(labels->size());
      for (float v : *labels) layer.colors.push_back(LabelColor(static_cast<long long>(std::lround(v))));
    } else if (li == 0 && scan->cloud.has_colors()) {
      layer.colors = scan->cloud.colors;
    } else {
      layer.colors = {li == 0 ? std::array<std::uint8_t, 3>{200, 200, 200} : LabelColor(static_cast<long long>(li) * 7)};
    }
    if (li == 0) layer.normals = std::move(scan->cloud.normals);
    if (!a.crop.empty()) {
      const std::vector<float>& b = a.crop;
      RenderLayer kept;
      kept.splat_radius_px = layer.splat_radius_px;
      const bool per_point = layer.colors.size() == layer.positions.size();
      const bool with_normals = layer.normals.size() == layer.positions.size();
      if (!per_point) kept.colors = layer.colors;
      for (std::size_t i = 0; i < layer.positions.size(); ++i) {
        const Eigen::Vector3f& p = layer.positions[i];
        if (p.x() < b[0] || p.y() < b[1] || p.z() < b[2] || p.x() > b[3] || p.y() > b[4] || p.z() > b[5]) continue;
        kept.positions.push_back(p);
        if (per_point) kept.colors.push_back(layer.colors[i]);
        if (with_normals) kept.normals.push_back(layer.normals[i]);
      }
      layer = std::move(kept);
    }
    layer.splat_radius_px = li == 0 ? 1 : 2;
    layer.on_top = li > 0;
    layers.push_back(std::move(layer));
  }
  auto img = RenderPoints(layers, a.options);
  if (!img.ok()) return Fail(img.status(), false);
  if (Status s = WritePng(a.out, img->width, img->height, img->rgb); !s.ok()) return Fail(s, false);
  std::fprintf(stderr, "symscan: wrote %s (%dx%d)\n", a.out.c_str(), img->width, img->height);
  return kExitOk;
}

}  // namespace

void AddLocalCommands(CLI::App& app, int& exit_code) {
  AddKeypointsCommand(app, exit_code);
  {
    CLI::App* c = app.add_subcommand("features", "extract MLS feature lines, the feature graph and bases");
    auto a = std::make_shared<JobCommand>();
    a->spec.kind = JobKind::kFeatures;
    AddJobCommandOptions(*c, *a);
    AddFeaturesOptions(*c, a->spec);
    c->callback([a, &exit_code] { exit_code = RunFeaturesCommand(*a); });
  }
  {
    CLI::App* c = app.add_subcommand("detect", "partial symmetries: urshapes, instances, labels (result.json)");
    auto a = std::make_shared<JobCommand>();
    AddJobCommandOptions(*c, *a);
    AddDetectOptions(*c, a->spec);
    c->add_option("--labels-las", a->labels_las, "LAS input: also write a LAS 1.4 copy with symmetry and instance as Extra Bytes");
    c->add_flag_function(
        "--no-global-reflections", [a](std::int64_t) { a->spec.detect.global_reflections.enabled = false; },
        "skip the mirror planes of the whole scan (result.json global_reflections)");
    c->add_flag_function(
        "--no-reflection-snap", [a](std::int64_t) { a->spec.detect.reflection_snap.enabled = false; },
        "keep mirrored instances' own maps instead of snapping them onto the global mirror planes");
    c->add_flag_function(
        "--no-concave-split", [a](std::int64_t) { a->spec.detect.symmetry.segments.split_concave = false; },
        "compare segments that match nothing only whole, not also cut at their concave creases");
    c->callback([a, &exit_code] { exit_code = RunDetectCommand(*a); });
  }
  {
    CLI::App* c = app.add_subcommand("grammar", "a shape grammar of a mesh: docking sites, dockers, rules, grids (grammar.json)");
    auto a = std::make_shared<GrammarCommand>();
    c->add_option("input", a->input, "the mesh (OBJ, PLY with faces, OFF, STL)")->required();
    c->add_option("--out", a->out, "the output directory")->required();
    c->add_option("--r", a->r, "similarity radius in input units (default: 1.6 % of the longest bounding-box side)");
    c->add_option("--voxels-per-r", a->grammar.voxels_per_r, "voxels per r: eps_s = r / this")->capture_default_str();
    c->add_option("--max-candidates", a->grammar.max_candidates, "candidate transformations kept from the detection")
        ->capture_default_str();
    c->add_option("--rule-trials", a->grammar.grammar.rule_trials, "sampled conflict-free sets per docker")
        ->capture_default_str();
    c->add_flag("--quiet", a->quiet, "no progress output");
    c->add_option("--log-level", a->log_level, "log level")
        ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}))
        ->capture_default_str();
    AddDetectOptions(*c, a->spec);
    c->callback([a, &exit_code] { exit_code = RunGrammarCommand(*a); });
  }
  {
    CLI::App* c = app.add_subcommand("check-similar",
                                      "whether every r-neighbourhood of SHAPE appears in EXEMPLAR (prints the passing share; exit 0 only when all pass)");
    auto a = std::make_shared<CheckSimilarCommand>();
    c->add_option("exemplar", a->exemplar, "the exemplar mesh")->required();
    c->add_option("shape", a->shape, "the mesh to check")->required();
    c->add_option("--r", a->r, "similarity radius in input units (default: 1.6 % of the exemplar's longest bounding-box side)");
    c->add_option("--failed", a->failed, "write the failing sample points as a PLY");
    c->add_option("--max-samples", a->options.max_samples, "shape neighbourhoods checked at most")->capture_default_str();
    c->add_option("--threads", a->threads, "worker threads; 0 = all cores")->capture_default_str();
    AddReadOptions(*c, a->read);
    c->callback([a, &exit_code] { exit_code = RunCheckSimilarCommand(*a); });
  }
  {
    CLI::App* c = app.add_subcommand("apply", "perform one docking site's shape operation on a grammar's exemplar (a PLY mesh)");
    auto a = std::make_shared<ApplyCommand>();
    c->add_option("dir", a->dir, "the directory symscan grammar wrote")->required();
    c->add_option("--site", a->site, "the docking site (grammar.json docking_sites id)")->required();
    c->add_option("--out", a->out, "the mesh to write (PLY)")->required();
    c->add_option("--threads", a->threads, "worker threads; 0 = all cores")->capture_default_str();
    c->callback([a, &exit_code] { exit_code = RunApplyCommand(*a); });
  }
  {
    CLI::App* c = app.add_subcommand("vary", "write random variations of a grammar's exemplar (PLY meshes), each checked for r-similarity");
    auto a = std::make_shared<VaryCommand>();
    c->add_option("dir", a->dir, "the directory symscan grammar wrote")->required();
    c->add_option("--out", a->out, "the directory to write variant_NNN.ply and variant_NNN.json into")->required();
    c->add_option("--count", a->count, "variants to write")->capture_default_str();
    c->add_option("--seed", a->seed, "random seed (variant k uses seed x 1000003 + k)")->capture_default_str();
    c->add_option("--max-operations", a->options.max_operations, "operations per variant at most")->capture_default_str();
    c->add_option("--max-failures", a->options.max_failures,
                  "failed draws in a row before the remaining sites keep their geometry")->capture_default_str();
    c->add_option("--check-samples", a->check_samples, "r-similarity samples per variant")->capture_default_str();
    c->add_option("--threads", a->threads, "worker threads; 0 = all cores")->capture_default_str();
    c->callback([a, &exit_code] { exit_code = RunVaryCommand(*a); });
  }
  {
    CLI::App* c = app.add_subcommand("resize", "resize a grid of a grammar's exemplar to given counts (a PLY mesh), checked for r-similarity");
    auto a = std::make_shared<ResizeCommand>();
    c->add_option("dir", a->dir, "the directory symscan grammar wrote")->required();
    c->add_option("--grid", a->grid, "the grid (grammar.json grids id)")->required();
    c->add_option("--counts", a->counts, "copies wanted per generator, comma-separated (A for a 1-grid)")->required()->delimiter(',');
    c->add_option("--out", a->out, "the mesh to write (PLY)")->required();
    c->add_option("--threads", a->threads, "worker threads; 0 = all cores")->capture_default_str();
    c->callback([a, &exit_code] { exit_code = RunResizeCommand(*a); });
  }
  {
    CLI::App* c = app.add_subcommand("info", "print what a scan or mesh file holds (LAS: header, VLRs, CRS, classes)");
    auto a = std::make_shared<InfoCommand>();
    c->add_option("input", a->input, "the scan or mesh")->required();
    c->add_flag("--json", a->json, "one JSON object (symscan.info/1) instead of text");
    AddReadOptions(*c, a->read);
    c->callback([a, &exit_code] { exit_code = RunInfoCommand(*a); });
  }
  {
    CLI::App* c = app.add_subcommand("render", "render points and lines to a PNG");
    auto a = std::make_shared<RenderCommand>();
    c->add_option("files", a->files, "BASE [OVERLAY...]: the base cloud, then overlays coloured by their labels")->required();
    c->add_option("--out", a->out, "the PNG to write")->required();
    std::vector<std::string> views;
    std::size_t default_view = 0;
    for (const auto& [name, view] : kViews) {
      if (view == a->options.view) default_view = views.size();
      views.push_back(name);
    }
    AddChoiceOption(*c, "--view", views, default_view, [a](std::size_t i) { a->options.view = kViews[i].second; },
                    "viewing direction");
    c->add_option("--width", a->options.width, "image width in pixels; the height follows the aspect")->capture_default_str();
    c->add_option("--color-by", a->color_by, "a scalar property of BASE to colour it by (default: its RGB, else grey)");
    c->add_option("--crop", a->crop, "xmin,ymin,zmin,xmax,ymax,zmax: keep only points inside, in BASE's relative frame")
        ->expected(6)
        ->delimiter(',');
    AddReadOptions(*c, a->read);
    c->callback([a, &exit_code] { exit_code = RunRenderCommand(*a); });
  }
}

}  // namespace symscan::cli
