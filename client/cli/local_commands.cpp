#include "client/cli/local_commands.h"

#include <cstdlib>
#include <optional>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <set>

#include <spdlog/spdlog.h>

#include "client/cli/exit_codes.h"
#include "client/cli/flags.h"
#include "client/cli/progress_printer.h"
#include "engine/core/point_cloud.h"
#include "engine/io/json.h"
#include "engine/io/las_reader.h"
#include "engine/io/las_writer.h"
#include "engine/io/png_writer.h"
#include "engine/io/read_scan.h"
#include "engine/visualize/render_points.h"
#include "engine/pipeline/features_output.h"
#include "engine/pipeline/detect_output.h"
#include "engine/pipeline/features_pipeline.h"
#include "engine/pipeline/nothing_found.h"
#include "engine/pipeline/run_job.h"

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

// Engine options shared by local commands (and, later, `submit`).
StatusOr<ReadOptions> ReadOptionsFromFlags(const Flags& f) {
  ReadOptions ro;
  if (auto v = f.Get("non-finite")) {
    if (*v == "drop") ro.non_finite = NonFinitePolicy::kDrop;
    else if (*v == "reject") ro.non_finite = NonFinitePolicy::kReject;
    else return InvalidArgumentError("--non-finite must be 'drop' or 'reject', got '" + *v + "'");
  }
  SYMSCAN_ASSIGN_OR_RETURN(auto mp, f.GetInt("max-points", 1, 4'000'000'000LL));
  if (mp) ro.max_points = static_cast<std::size_t>(*mp);
  return ro;
}

}  // namespace

namespace {

const std::set<std::string> kFeatureFlags = {"epsilon-res", "threads", "seed", "non-finite", "max-points", "normals",
                                             "mesh-lines", "log-level", "spacing", "output-frame"};

// --output-frame input|local (default input).
StatusOr<OutputFrame> OutputFrameFromFlags(const Flags& f) {
  const std::string v = f.Get("output-frame").value_or("input");
  if (v == "input") return OutputFrame::kInput;
  if (v == "local") return OutputFrame::kLocal;
  return InvalidArgumentError("--output-frame must be input or local, not '" + v + "'");
}

// Engine options shared by `features` and `detect`; fails on the first bad flag.
StatusOr<FeaturesOptions> FeaturesOptionsFromFlags(const Flags& f) {
  FeaturesOptions fo;
  SYMSCAN_ASSIGN_OR_RETURN(fo.epsilon_res, f.GetDouble("epsilon-res"));
  SYMSCAN_ASSIGN_OR_RETURN(auto th, f.GetInt("threads", 0, 1024));
  if (th) fo.threads = static_cast<int>(*th);
  SYMSCAN_ASSIGN_OR_RETURN(auto seed, f.GetInt("seed", 0, INT64_MAX));
  if (seed) fo.seed = static_cast<std::uint64_t>(*seed);
  fo.mls_projection = f.Has("mls");
  if (auto v = f.Get("normals")) {
    if (*v == "auto") fo.normals = NormalsMode::kAuto;
    else if (*v == "estimate") fo.normals = NormalsMode::kEstimate;
    else return InvalidArgumentError("--normals must be 'auto' or 'estimate'");
  }
  if (auto v = f.Get("spacing")) {
    auto statistic = ParseSpacingStatistic(*v);
    if (!statistic.ok()) return InvalidArgumentError("--spacing " + statistic.status().message());
    fo.spacing_statistic = *statistic;
  }
  if (auto v = f.Get("mesh-lines")) {
    if (*v == "exact") fo.mesh_lines = MeshLinesMode::kExact;
    else if (*v == "mls") fo.mesh_lines = MeshLinesMode::kMls;
    else return InvalidArgumentError("--mesh-lines must be 'exact' or 'mls'");
  }
  if (auto v = f.Get("log-level")) spdlog::set_level(spdlog::level::from_str(*v));
  return fo;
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

std::set<std::string> With(std::set<std::string> a, const std::set<std::string>& b) {
  a.insert(b.begin(), b.end());
  return a;
}

}  // namespace

int RunFeaturesCommand(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, With(kFeatureFlags, {"out"}), {"mls", "quiet"});
  if (!flags.ok()) return Fail(flags.status(), false);
  const Flags& f = *flags;
  if (f.positional().size() != 1 || !f.Get("out")) {
    std::fprintf(stderr, "usage: symscan features INPUT --out DIR [options]  (see symscan help)\n");
    return kExitUsage;
  }
  auto fo = FeaturesOptionsFromFlags(f);
  if (!fo.ok()) return Fail(fo.status(), false);
  // Parameters are checked before any work: options are validated first, then the job runs.
  if (Status s = fo->Validate(); !s.ok()) return Fail(s, false);
  auto ro = ReadOptionsFromFlags(f);
  if (!ro.ok()) return Fail(ro.status(), false);
  JobSpec spec{.kind = JobKind::kFeatures, .read = *ro, .detect = {.features = *fo}, .input_name = ""};
  auto frame = OutputFrameFromFlags(f);
  if (!frame.ok()) return Fail(frame.status(), false);
  spec.output_frame = *frame;
  CommandProgress cp(f.Has("quiet"));
  auto outcome = RunJob(f.positional()[0], spec, *f.Get("out"), cp.progress);
  cp.printer.Finish();
  if (!outcome.ok()) return Fail(outcome.status(), true);
  const FeaturesResult& r = *outcome->features;
  std::fprintf(stderr, "symscan: %zu points, epsilon_res %.6g (%s), %zu line samples, %zu clusters, %zu bases -> %s\n",
               r.cloud.size(), r.epsilon_res.value, r.epsilon_res.derivation.c_str(), r.lines.size(),
               r.graph.clusters.size(), r.bases.size(), f.Get("out")->c_str());
  return kExitOk;
}

namespace {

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

}  // namespace

int RunDetectCommand(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, With(kFeatureFlags, {"out", "max-outer", "min-points", "trials", "candidates", "min-match-score",
                                                       "max-failed-rounds", "lattice-rounds", "labels-las"}),
                            {"mls", "quiet", "reconstruct", "no-global-reflections"});
  if (!flags.ok()) return Fail(flags.status(), false);
  const Flags& f = *flags;
  if (f.positional().size() != 1 || !f.Get("out")) {
    std::fprintf(stderr, "usage: symscan detect INPUT --out DIR [options]  (see symscan help)\n");
    return kExitUsage;
  }
  DetectOptions o;
  auto fo = FeaturesOptionsFromFlags(f);
  if (!fo.ok()) return Fail(fo.status(), false);
  o.features = *fo;
  o.reconstruct = f.Has("reconstruct");
  o.global_reflections.enabled = !f.Has("no-global-reflections");
  auto outer = f.GetInt("max-outer", 0, 100000);
  auto minp = f.GetInt("min-points", 0, INT64_MAX);
  auto trials = f.GetInt("trials", 0, 100000);
  auto cands = f.GetInt("candidates", 0, 1000);
  auto score = f.GetDouble("min-match-score");
  auto failed = f.GetInt("max-failed-rounds", 1, 1000);
  auto lattice = f.GetInt("lattice-rounds", 0, 1000);
  for (const Status& s : {outer.status(), minp.status(), trials.status(), cands.status(), score.status(), failed.status(),
                          lattice.status()})
    if (!s.ok()) return Fail(s, false);
  if (*lattice) o.symmetry.lattice.rounds = static_cast<int>(**lattice);
  if (*failed) o.symmetry.max_failed_rounds = static_cast<int>(**failed);
  if (*outer) o.symmetry.max_outer = static_cast<int>(**outer);
  if (*minp) o.symmetry.min_points = static_cast<std::size_t>(**minp);
  if (*trials) o.symmetry.inner.trials = static_cast<int>(**trials);
  if (*cands) o.symmetry.candidates.candidates = static_cast<int>(**cands);
  if (*score) o.symmetry.inner.min_match_score = **score;
  auto ro = ReadOptionsFromFlags(f);
  if (!ro.ok()) return Fail(ro.status(), false);
  JobSpec spec{.kind = JobKind::kDetect, .read = *ro, .detect = o, .input_name = ""};
  auto frame = OutputFrameFromFlags(f);
  if (!frame.ok()) return Fail(frame.status(), false);
  spec.output_frame = *frame;
  if (Status s = spec.Validate(); !s.ok()) return Fail(s, false);
  const std::optional<std::string> labels_las = f.Get("labels-las");
  if (labels_las && labels_las->empty()) return Fail(InvalidArgumentError("--labels-las needs a file name"), false);
  if (labels_las) {
    // Checked before the work: the input must be a LAS file.
    std::ifstream probe(f.positional()[0], std::ios::binary);
    char magic[4] = {};
    probe.read(magic, 4);
    if (std::string(magic, 4) != "LASF")
      return Fail(InvalidArgumentError("--labels-las needs a LAS input; " + f.positional()[0] + " is not one"), false);
  }
  CommandProgress cp(f.Has("quiet"));
  auto outcome = RunJob(f.positional()[0], spec, *f.Get("out"), cp.progress);
  cp.printer.Finish();
  if (!outcome.ok()) return Fail(outcome.status(), true);
  const DetectResult& r = *outcome->detect;
  std::size_t instances = 0;
  for (const auto& s : r.detection.symmetries) instances += s.instances.size();
  std::fprintf(stderr, "symscan: %zu points, %zu symmetries, %zu instances, %zu relations -> %s\n", r.features.cloud.size(),
               r.detection.symmetries.size(), instances, r.detection.relations.size(), f.Get("out")->c_str());
  if (const std::string why = NothingFoundReason(r, spec.detect); !why.empty()) std::fprintf(stderr, "symscan: nothing found: %s\n", why.c_str());
  if (labels_las) {
    if (Status s = WriteLabelsLas(f.positional()[0], *outcome, *labels_las); !s.ok()) return Fail(s, true);
    std::fprintf(stderr, "symscan: labels -> %s\n", labels_las->c_str());
  }
  return kExitOk;
}

namespace {

Json Vec3Json(const Eigen::Vector3d& v) { return Json::ArrayOf(std::vector<double>{v.x(), v.y(), v.z()}); }

// `symscan info --json`: the schema is in docs/output-format.md ("symscan.info/1").
Json InfoJson(const std::string& input, const ScanData& scan) {
  const PointCloud& c = scan.cloud;
  Json j = Json::MakeObject();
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
    m = Json::MakeObject();
    m["vertices"] = scan.mesh->vertices.size();
    m["triangles"] = scan.mesh->faces.size();
  }
  if (scan.las) {
    const LasInfo& l = *scan.las;
    Json& o = j["las"];
    o = Json::MakeObject();
    o["version"] = std::to_string(l.version_major) + "." + std::to_string(l.version_minor);
    o["point_format"] = l.point_format;
    o["record_length"] = l.record_length;
    o["point_fields"] = Json::ArrayOf(LasPointFields(l.point_format));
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
    Json vlrs = Json::MakeArray();
    for (const LasVlr& v : l.vlrs) {
      Json jv = Json::MakeObject();
      jv["user_id"] = v.user_id;
      jv["record_id"] = v.record_id;
      jv["length"] = v.length;
      jv["description"] = v.description;
      jv["extended"] = v.extended;
      vlrs.push_back(std::move(jv));
    }
    o["vlrs"] = std::move(vlrs);
    Json classes = Json::MakeObject();
    for (std::size_t k = 0; k < l.classification_counts.size(); ++k)
      if (l.classification_counts[k] > 0) classes[std::to_string(k)] = l.classification_counts[k];
    o["classification_counts"] = std::move(classes);
    Json returns = Json::MakeObject();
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

}  // namespace

int RunInfoCommand(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, {"non-finite", "max-points"}, {"json"});
  if (!flags.ok()) return Fail(flags.status(), false);
  if (flags->positional().size() != 1) {
    std::fprintf(stderr, "usage: symscan info INPUT [--json]\n");
    return kExitUsage;
  }
  auto ro = ReadOptionsFromFlags(*flags);
  if (!ro.ok()) return Fail(ro.status(), false);
  const std::string input = flags->positional()[0];
  auto scan = ReadScan(input, *ro);
  if (!scan.ok()) return Fail(scan.status(), true);
  if (flags->Has("json")) {
    std::printf("%s\n", InfoJson(input, *scan).Dump().c_str());
  } else {
    PrintInfo(input, *scan);
  }
  return kExitOk;
}

int RunRenderCommand(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, {"out", "view", "width", "color-by", "max-points", "crop"}, {});
  if (!flags.ok()) return Fail(flags.status(), false);
  const Flags& f = *flags;
  if (f.positional().empty() || !f.Get("out")) {
    std::fprintf(stderr, "usage: symscan render BASE [OVERLAY...] --out IMAGE.png [--view front|back|top|side|iso] [--width PX] [--color-by PROPERTY]\n");
    return kExitUsage;
  }
  RenderOptions ro;
  if (auto v = f.Get("view")) {
    if (*v == "front") ro.view = RenderView::kFront;
    else if (*v == "back") ro.view = RenderView::kBack;
    else if (*v == "top") ro.view = RenderView::kTop;
    else if (*v == "side") ro.view = RenderView::kSide;
    else if (*v == "iso") ro.view = RenderView::kIso;
    else return Fail(InvalidArgumentError("--view must be front, back, top, side or iso"), false);
  }
  auto w = f.GetInt("width", 16, 16384);
  if (!w.ok()) return Fail(w.status(), false);
  if (*w) ro.width = static_cast<int>(**w);
  const std::string color_by = f.Get("color-by").value_or("");
  // --crop xmin,ymin,zmin,xmax,ymax,zmax in the base file's relative frame.
  std::optional<std::array<float, 6>> crop;
  if (auto c = f.Get("crop")) {
    std::array<float, 6> b{};
    std::string rest = *c;
    for (int i = 0; i < 6; ++i) {
      const auto comma = rest.find(',');
      const std::string tok = rest.substr(0, comma);
      char* end = nullptr;
      b[i] = std::strtof(tok.c_str(), &end);
      if (tok.empty() || end != tok.c_str() + tok.size() || (i < 5 && comma == std::string::npos)) {
        return Fail(InvalidArgumentError("--crop expects xmin,ymin,zmin,xmax,ymax,zmax"), false);
      }
      rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
    }
    crop = b;
  }
  std::vector<RenderLayer> layers;
  Eigen::Vector3d base_origin = Eigen::Vector3d::Zero();
  for (std::size_t li = 0; li < f.positional().size(); ++li) {
    const std::string& path = f.positional()[li];
    ReadOptions opts;
    opts.keep_extra_properties = true;
    auto scan = ReadScan(path, opts);
    if (!scan.ok()) return Fail(scan.status(), true);
    if (li == 0) base_origin = scan->cloud.origin;
    RenderLayer layer;
    const Eigen::Vector3f shift = (scan->cloud.origin - base_origin).cast<float>();
    layer.positions = std::move(scan->cloud.positions);
    for (auto& p : layer.positions) p += shift;
    // Overlays are coloured by their cluster/label property; the base by --color-by or RGB.
    const std::string prop = li == 0 ? color_by : "cluster";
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
    if (crop) {
      const auto& b = *crop;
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
  auto img = RenderPoints(layers, ro);
  if (!img.ok()) return Fail(img.status(), false);
  if (Status s = WritePng(*f.Get("out"), img->width, img->height, img->rgb); !s.ok()) return Fail(s, false);
  std::fprintf(stderr, "symscan: wrote %s (%dx%d)\n", f.Get("out")->c_str(), img->width, img->height);
  return kExitOk;
}

}  // namespace symscan::cli
