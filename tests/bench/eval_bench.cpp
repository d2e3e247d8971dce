// symscan-bench eval: detection with default options on scenes built by tests/eval (scene
// families the detector's own tests never use), scored by strict recall and geometric precision
// (tests/eval/detection_metrics.h). Scenes come in two fixed sets: the tuning set (scene seeds
// 1-2) and the held-out set (scene seeds 101-102) that no default is chosen on. Each scene runs
// clean and noisy (range noise 0.5 x spacing, missing-data holes), each with detection seeds
// 1..3. Prints one line per run, then per-family and per-set means side by side.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <unistd.h>

#include "client/cli/flags.h"
#include "engine/io/ply_writer.h"
#include "engine/io/read_scan.h"
#include "engine/pipeline/detect_pipeline.h"
#include "engine/pipeline/peak_memory.h"
#include "engine/spatial/kd_tree.h"
#include "tests/eval/detection_metrics.h"
#include "tests/eval/scene_families.h"

namespace symscan::bench {
namespace {

struct RunRow {
  std::string set, family, condition;
  eval::DetectionScore score;
  double seconds = 0;
  std::size_t points = 0;
};

std::vector<std::uint64_t> ParseList(const std::string& s) {
  std::vector<std::uint64_t> out;
  std::size_t pos = 0;
  while (pos < s.size()) {
    const std::size_t comma = s.find(',', pos);
    out.push_back(std::stoull(s.substr(pos, comma - pos)));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}

std::vector<std::string> ParseNames(const std::string& s) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (pos <= s.size()) {
    const std::size_t comma = s.find(',', pos);
    out.push_back(s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}

double MedianSpacing(const std::vector<Eigen::Vector3f>& points) {
  if (points.size() < 2) return 0;
  const KdTree tree(points);
  std::vector<float> d;
  std::vector<Neighbor> nn;
  const std::size_t step = std::max<std::size_t>(1, points.size() / 20000);
  for (std::size_t i = 0; i < points.size(); i += step) {
    tree.Knn(points[i], 2, nn);
    if (nn.size() == 2) d.push_back(std::sqrt(nn[1].second));
  }
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

// One scene, one detection seed, as a user runs it: the scan goes through a PLY file.
// With `write_dir`, the scan is also written there with its truth (element, type) and the
// detection's labels (symmetry, instance) as int properties, to render or open in a viewer.
bool RunOne(const eval::EvalScene& scene, const eval::SimulatedScan& scan, double tolerance, std::uint64_t seed,
            const DetectOptions& base, const std::string& write_dir, bool verbose, eval::DetectionScore& score,
            double& seconds) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("symscan-eval-" + std::to_string(::getpid()) + ".ply")).string();
  if (Status st = WritePly(path, scan.cloud); !st.ok()) {
    std::fprintf(stderr, "%s: %s\n", scene.name.c_str(), st.ToString().c_str());
    return false;
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto in = ReadScan(path);
  std::error_code ec;
  std::filesystem::remove(path, ec);
  if (!in.ok()) {
    std::fprintf(stderr, "%s: %s\n", scene.name.c_str(), in.status().ToString().c_str());
    return false;
  }
  DetectOptions o = base;
  o.features.seed = o.symmetry.seed = seed;
  auto r = RunDetect(std::move(in).value(), o);
  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!r.ok()) {
    std::fprintf(stderr, "%s: %s\n", scene.name.c_str(), r.status().ToString().c_str());
    return false;
  }
  eval::DetectionLabels labels;
  const std::size_t n = scan.cloud.size();
  labels.point_symmetry.assign(n, -1);
  labels.point_instance.assign(n, -1);
  for (std::size_t k = 0; k < r->features.cloud.size(); ++k) {
    const std::uint32_t i = r->features.input_index[k];
    labels.point_symmetry[i] = r->detection.point_symmetry[k];
    labels.point_instance[i] = r->detection.point_instance[k];
  }
  // Transforms are in the processed cloud's frame; the scan read back shares the input's origin.
  const Eigen::Vector3d shift = r->features.cloud.origin - scan.cloud.origin;
  for (const auto& sym : r->detection.symmetries) {
    std::vector<RigidTransform> ts;
    for (const auto& t : sym.instances) {
      ts.push_back(RigidTransform::Translation(shift) * t * RigidTransform::Translation(-shift));
    }
    labels.transforms.push_back(std::move(ts));
  }
  if (!write_dir.empty()) {
    std::string file = scene.name + "-d" + std::to_string(seed) + ".ply";
    std::replace(file.begin(), file.end(), '/', '-');
    std::replace(file.begin(), file.end(), ' ', '_');
    std::vector<std::int32_t> type(n, -1);
    for (std::size_t i = 0; i < n; ++i) {
      if (scan.element[i] >= 0) type[i] = scene.mesh.elements[static_cast<std::size_t>(scan.element[i])].type;
    }
    const auto ints = [](const std::vector<int>& v) { return std::vector<std::int32_t>(v.begin(), v.end()); };
    if (Status st = WritePly((std::filesystem::path(write_dir) / file).string(), scan.cloud,
                             {{"element", ints(scan.element)}, {"type", type}, {"symmetry", ints(labels.point_symmetry)},
                              {"instance", ints(labels.point_instance)}});
        !st.ok()) {
      std::fprintf(stderr, "%s\n", st.ToString().c_str());
    }
  }
  auto s = eval::ScoreDetection(scene.mesh, scan, labels, {.tolerance = tolerance});
  if (!s.ok()) {
    std::fprintf(stderr, "%s: %s\n", scene.name.c_str(), s.status().ToString().c_str());
    return false;
  }
  score = *s;
  if (verbose) {
    for (std::size_t k = 0; k < r->detection.symmetries.size(); ++k) {
      const auto& sym = r->detection.symmetries[k];
      std::printf("      symmetry %2zu %-18s %3zu instances (%zu by completion), %4zu of %4zu pairs wrong, %.2f of its points "
                  "background\n", k, SymmetrySourceName(sym.found_by), sym.instances.size(), sym.added_by_completion,
                  score.symmetry_wrong_pairs[k], score.symmetry_pairs[k], score.symmetry_background[k]);
    }
  }
  if (score.symmetries == 0) {
    for (const auto& w : r->features.warnings) std::printf("      warning: %s\n", w.c_str());
  }
  return true;
}

struct Mean {
  double recall = 0, loose = 0, pair_weight = 0, correct_weight = 0, background = 0, seconds = 0;
  std::size_t runs = 0, mixed = 0;
  void Add(const RunRow& r) {
    recall += r.score.recall_strict;
    loose += r.score.recall_loose;
    pair_weight += r.score.pair_weight;
    correct_weight += r.score.correct_pair_weight;
    background += r.score.background_labelled;
    seconds += r.seconds;
    mixed += r.score.mixed_type_symmetries;
    ++runs;
  }
  void Print(const std::string& label) const {
    const double k = runs ? 1.0 / static_cast<double>(runs) : 0;
    const double precision = pair_weight > 0 ? correct_weight / pair_weight : 1.0;
    std::printf("  %-34s %4zu  %7.3f  %7.3f  %9.3f  %10.3f  %6.1f  %8.1f\n", label.c_str(), runs, recall * k, loose * k,
                precision, background * k, static_cast<double>(mixed) * k, seconds * k);
  }
};

void PrintHeader(const char* title) {
  std::printf("\n== %s\n  %-34s %4s  %7s  %7s  %9s  %10s  %6s  %8s\n", title, "", "runs", "recall", "loose", "precision",
              "background", "mixed", "seconds");
}

}  // namespace

int RunEvalBench(const std::vector<std::string>& args) {
  auto flags = cli::Flags::Parse(args, {"set", "families", "seeds", "scene-seeds", "conditions", "threads", "write",
                                                  "corner-window-scale", "smoothing-max-angle", "min-feature-voxels",
                                                  "min-feature-support", "score-exponent", "trace-rounds", "max-flat-steps"}, {"verbose"});
  if (!flags.ok()) {
    std::fprintf(stderr, "symscan-bench eval: %s\n", flags.status().ToString().c_str());
    return 2;
  }
  const std::string set = flags->Get("set").value_or("all");
  if (set != "all" && set != "tuning" && set != "heldout") {
    std::fprintf(stderr, "symscan-bench eval: --set takes all, tuning or heldout, not '%s'\n", set.c_str());
    return 2;
  }
  std::vector<std::string> families = eval::EvalFamilies();
  if (auto f = flags->Get("families")) families = ParseNames(*f);
  for (const auto& f : families) {
    if (std::find(eval::EvalFamilies().begin(), eval::EvalFamilies().end(), f) == eval::EvalFamilies().end()) {
      std::fprintf(stderr, "symscan-bench eval: unknown family '%s'\n", f.c_str());
      return 2;
    }
  }
  std::vector<std::uint64_t> seeds = {1, 2, 3};
  if (auto s = flags->Get("seeds")) seeds = ParseList(*s);
  std::vector<std::string> conditions = {"clean", "noisy"};
  if (auto c = flags->Get("conditions")) conditions = ParseNames(*c);
  DetectOptions base;
  // Ablations: one option changed from its default for every run.
  if (auto v = flags->GetDouble("corner-window-scale"); v.ok() && *v) base.features.lines.corner_window_scale = **v;
  if (auto v = flags->GetDouble("smoothing-max-angle"); v.ok() && *v) base.features.normal_smoothing_max_angle = **v;
  if (auto v = flags->GetInt("min-feature-voxels", 0, 1 << 30); v.ok() && *v) base.symmetry.validation.min_feature_voxels = static_cast<std::size_t>(**v);
  if (auto v = flags->GetDouble("min-feature-support"); v.ok() && *v) base.symmetry.validation.min_feature_support = **v;
  if (auto v = flags->GetDouble("score-exponent"); v.ok() && *v) base.symmetry.validation.score_exponent = **v;
  if (auto v = flags->GetInt("trace-rounds", 0, 100); v.ok() && *v) base.features.lines.trace_rounds = static_cast<int>(**v);
  if (auto v = flags->GetInt("max-flat-steps", -1, 1000); v.ok() && *v) base.symmetry.validation.max_flat_steps = static_cast<int>(**v);
  if (Status st = base.Validate(); !st.ok()) {
    std::fprintf(stderr, "symscan-bench eval: %s\n", st.ToString().c_str());
    return 2;
  }
  const std::string write_dir = flags->Get("write").value_or("");
  const bool verbose = flags->Has("verbose");
  if (!write_dir.empty()) std::filesystem::create_directories(write_dir);
  if (auto t = flags->GetInt("threads", 0, 1024); t.ok() && *t) base.features.threads = static_cast<int>(**t);

  std::vector<std::pair<std::string, std::vector<std::uint64_t>>> sets;
  if (set != "heldout") sets.push_back({"tuning", {1, 2}});
  if (set != "tuning") sets.push_back({"heldout", {101, 102}});
  if (auto ss = flags->Get("scene-seeds")) sets = {{"custom", ParseList(*ss)}};

  std::vector<RunRow> rows;
  std::printf("%-34s %8s %5s %7s %7s %9s %6s %5s %10s %7s\n", "scene", "points", "seed", "recall", "loose", "precision",
              "pairs", "syms", "background", "seconds");
  for (const auto& [set_name, scene_seeds] : sets) {
    for (const std::string& family : families) {
      for (const std::uint64_t scene_seed : scene_seeds) {
        for (const std::string& condition : conditions) {
          const eval::EvalScene scene =
              eval::BuildEvalScene({.family = family, .seed = scene_seed, .noisy = condition == "noisy"});
          const eval::SimulatedScan scan = eval::SimulateScan(scene.mesh, scene.scanner);
          const double spacing = MedianSpacing(scan.cloud.positions);
          const double tolerance = 2.5 * spacing + 3.0 * scene.scanner.range_noise;
          for (const std::uint64_t seed : seeds) {
            RunRow row{set_name, family, condition, {}, 0, scan.cloud.size()};
            if (!RunOne(scene, scan, tolerance, seed, base, write_dir, verbose, row.score, row.seconds)) return 1;
            std::printf("%-34s %8zu %5llu %7.3f %7.3f %9.3f %6zu %5zu %10.3f %7.1f\n", (set_name + " " + scene.name).c_str(),
                        row.points, static_cast<unsigned long long>(seed), row.score.recall_strict, row.score.recall_loose,
                        row.score.precision, row.score.pairs, row.score.symmetries, row.score.background_labelled,
                        row.seconds);
            std::fflush(stdout);
            rows.push_back(row);
          }
        }
      }
    }
  }
  PrintHeader("per family and condition (means over scene and detection seeds)");
  std::map<std::string, Mean> by_family;
  for (const auto& r : rows) by_family[r.set + " " + r.family + " " + r.condition].Add(r);
  for (const auto& [k, m] : by_family) m.Print(k);
  PrintHeader("per set (means over every run)");
  std::map<std::string, Mean> by_set;
  for (const auto& r : rows) by_set[r.set + " " + r.condition].Add(r);
  for (const auto& [k, m] : by_set) m.Print(k);
  std::printf("\npeak RSS %.0f MiB. recall: strict (one instance covers half of an element, another instance half of "
              "another copy); loose: one symmetry does; precision: geometric (T_j T_i^-1 carries instance i onto the "
              "surface), pooled over the runs' instance pairs; background: share of plate/wall/floor points labelled; mixed: symmetries per run whose "
              "instances sit on different element types.\n",
              PeakMemoryMb());
  return 0;
}

}  // namespace symscan::bench
