// Benchmark of `detect` end to end (reading, features, detection) on generated facades and
// city blocks (a street of buildings) of several sizes, the glyph plate (with ground truth) and
// real scans given as files. Prints seconds per stage, peak memory, recall/precision where
// ground truth exists, and the scaling exponent between the two largest sizes per scene.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cmath>
#include <cstdio>
#include <optional>
#include <map>
#include <string>
#include <vector>

#include <unistd.h>

#include "tests/bench/flags.h"
#include "engine/io/ply_writer.h"
#include "engine/io/read_scan.h"
#include "engine/pipeline/detect_pipeline.h"
#include "engine/pipeline/peak_memory.h"
#include "tests/support/facade_scene.h"
#include "tests/support/glyph_plate.h"

namespace symscan::bench {
namespace {

double Total(const DetectResult& r, double extra) {
  double t = extra;
  for (const auto& s : r.features.timings) t += s.seconds;
  for (const auto& s : r.timings) t += s.seconds;
  return t;
}

void PrintRun(const char* name, const DetectResult& r, double read_s) {
  std::printf("== %s: %zu points, eps_res %.4g, %zu lines, %zu bases\n", name, r.features.cloud.size(),
              r.features.epsilon_res.value, r.features.lines.size(), r.features.bases.size());
  if (read_s > 0) std::printf("    %-20s %8.3f s\n", "read", read_s);
  for (const auto& s : r.features.timings) std::printf("    %-20s %8.3f s\n", s.stage.c_str(), s.seconds);
  for (const auto& s : r.timings) std::printf("    %-20s %8.3f s\n", s.stage.c_str(), s.seconds);
  std::printf("      (inner loops %.3f s, validation %.3f s, refinement %.3f s, completion %.3f s)\n", r.detection.inner_loop_s,
              r.detection.validation_s, r.detection.refinement_s, r.detection.completion_s);
  std::size_t instances = 0;
  for (const auto& s : r.detection.symmetries) instances += s.instances.size();
  std::printf("    %-20s %8.3f s   (%zu symmetries, %zu instances, %zu relations; peak RSS %.0f MiB)\n", "TOTAL",
              Total(r, read_s), r.detection.symmetries.size(), instances, r.detection.relations.size(), PeakMemoryMb());
}

// Instance recall and precision against per-input-point ground-truth labels (-1 = none):
// a detected instance counts for the labelled element most of its points lie on.
// Returns the recall.
double PrintRecall(const DetectResult& r, const std::vector<int>& truth, const char* what) {
  std::map<std::pair<int, int>, std::map<int, std::size_t>> hist;
  std::size_t relevant = 0, background = 0, background_labelled = 0;
  for (std::size_t i = 0; i < r.features.cloud.size(); ++i) {
    const int g = truth[r.features.input_index[i]];
    if (g < 0) {
      ++background;
      background_labelled += r.detection.point_symmetry[i] >= 0 ? 1 : 0;
      continue;
    }
    ++relevant;
    if (r.detection.point_symmetry[i] >= 0) ++hist[{r.detection.point_symmetry[i], r.detection.point_instance[i]}][g];
  }
  std::size_t labelled = 0, pure = 0;
  for (const auto& [k, h] : hist) {
    std::size_t best = 0;
    for (const auto& [g, c] : h) labelled += c, best = std::max(best, c);
    pure += best;
  }
  const double recall = relevant ? static_cast<double>(pure) / static_cast<double>(relevant) : 0.0;
  std::printf("    recall %.4f, precision %.4f (%s); background (wall/plate) points labelled: %.4f\n", recall,
              labelled ? static_cast<double>(pure) / static_cast<double>(labelled) : 0.0, what,
              background ? static_cast<double>(background_labelled) / static_cast<double>(background) : 0.0);
  return recall;
}

constexpr const char* kFacadeTruth = "points of windows, doors and balconies; tests/support/facade_scene.h";

// Detection on a generated scene (generated in `gen_s`, not counted), as a user runs it: the
// scene is written to a binary PLY in the temp directory and freed, then read back (counted)
// and detected. Prints its stages and recall against `truth`; on failure prints why and
// returns nothing. (Run on the in-memory scene instead, the 8M-point city block's detection
// measured 1.5x slower than `symscan detect` on the same file: the generator's heap.)
struct SceneRun {
  DetectResult result;
  double recall = 0;
};

std::optional<SceneRun> RunScene(const std::string& name, PointCloud cloud, const std::vector<int>& truth,
                                 const DetectOptions& o, double gen_s, const char* truth_note) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("symscan-bench-" + std::to_string(::getpid()) + ".ply")).string();
  if (Status st = WritePly(path, cloud); !st.ok()) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), st.ToString().c_str());
    return std::nullopt;
  }
  cloud = PointCloud();  // free the generated copy before the run
  const auto t0 = std::chrono::steady_clock::now();
  auto in = ReadScan(path);
  const double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::error_code ec;
  std::filesystem::remove(path, ec);
  if (!in.ok()) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), in.status().ToString().c_str());
    return std::nullopt;
  }
  auto r = RunDetect(std::move(in).value(), o);
  if (!r.ok()) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), r.status().ToString().c_str());
    return std::nullopt;
  }
  std::printf("    (generated in %.3f s, not counted)\n", gen_s);
  PrintRun(name.c_str(), *r, read_s);
  const double recall = PrintRecall(*r, truth, truth_note);
  return SceneRun{std::move(r).value(), recall};
}

// The baseline: the thesis' method as this code runs it without what goes beyond the thesis
// for speed -- one thread (the thesis is single-threaded), every plane fit on the
// full-resolution cloud (ValidationOptions::fit_spacing_res = 0, fit_fraction = 1: no thinned
// fit subset) and no free-point trees. Everything else (the searches, completion) stays, so
// the ratio is what threads, thinning and the free-point trees buy on this scene.
DetectOptions BaselineOptions(DetectOptions o) {
  o.features.threads = 1;
  o.symmetry.validation.fit_spacing_res = 0;
  o.symmetry.validation.fit_fraction = 1;
  o.symmetry.free_point_trees = false;
  return o;
}

// Runs the baseline on the same scene after ours and prints both, side by side, with the ratio.
bool RunBaseline(const std::string& name, const PointCloud& cloud, const std::vector<int>& truth, const DetectOptions& o,
                 const char* truth_note, const SceneRun& ours) {
  auto base = RunScene("baseline (1 thread, full-resolution fits, no free-point trees): " + name, cloud, truth,
                       BaselineOptions(o), 0, truth_note);
  if (!base) return false;
  const double b = Total(base->result, 0), u = Total(ours.result, 0);
  std::printf("== %s: baseline %.3f s, ours %.3f s (features + detection): ours is %.2fx faster; recall baseline %.4f, "
              "ours %.4f\n", name.c_str(), b, u, u > 0 ? b / u : 0.0, base->recall, ours.recall);
  return true;
}

}  // namespace

int RunDetectBench(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, {"sizes", "threads", "min-match-score", "spacing", "epsilon-res", "seed", "stations", "scenes", "split-concave"},
                                 {"no-glyphs", "no-noisy-facade", "no-baseline"});
  if (!flags.ok()) {
    std::fprintf(stderr, "symscan-bench: %s\n", flags.status().ToString().c_str());
    return 2;
  }
  std::vector<std::size_t> sizes = {1'000'000, 8'000'000};
  if (auto s = flags->Get("sizes")) {
    sizes.clear();
    std::size_t pos = 0;
    while (pos < s->size()) {
      const std::size_t comma = s->find(',', pos);
      sizes.push_back(static_cast<std::size_t>(std::stod(s->substr(pos, comma - pos))));
      if (comma == std::string::npos) break;
      pos = comma + 1;
    }
  }
  DetectOptions o;
  if (auto t = flags->GetInt("threads", 0, 1024); t.ok() && *t) o.features.threads = static_cast<int>(**t);
  if (auto m = flags->GetDouble("min-match-score"); m.ok() && *m) o.symmetry.inner.min_match_score = **m;
  if (auto e = flags->GetDouble("epsilon-res"); e.ok() && *e) o.features.epsilon_res = **e;
  if (auto sc = flags->GetInt("split-concave", 0, 1); sc.ok() && *sc) o.symmetry.segments.split_concave = **sc != 0;
  int stations = 3;
  if (auto st = flags->GetInt("stations", 1, 64); st.ok() && *st) stations = static_cast<int>(**st);
  if (auto sd = flags->GetInt("seed", 0, 1ll << 62); sd.ok() && *sd) o.features.seed = o.symmetry.seed = static_cast<std::uint64_t>(**sd);
  if (auto sp = flags->Get("spacing")) {
    auto statistic = ParseSpacingStatistic(*sp);
    if (!statistic.ok()) {
      std::fprintf(stderr, "symscan-bench: --spacing %s\n", statistic.status().message().c_str());
      return 2;
    }
    o.features.spacing_statistic = *statistic;
  }


  const bool baseline = !flags->Has("no-baseline");
  // Glyph plate with ground truth.
  if (!flags->Has("no-glyphs")) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto plate = testing::GenerateGlyphPlate({.noise = 0.0045, .seed = 5});
    const double gen = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    DetectOptions go = o;
    go.symmetry.inner.min_match_score = 8;
    const char* name = "glyph plate (noise 0.5 eps_res)";
    const char* note = "glyph points; see tests/engine/symmetry/detect_symmetries_test.cpp";
    auto ours = RunScene(name, plate.cloud, plate.label, go, gen, note);
    if (!ours) return 1;
    if (baseline && !RunBaseline(name, plate.cloud, plate.label, go, note, *ours)) return 1;
  }
  // The noise target on the facade too: 1M points, 3 stations, 7 mm range noise, i.e.
  // 0.5 eps_res of this facade (eps_res = 0.014, its density spacing).
  if (!flags->Has("no-noisy-facade")) {
    const auto t0 = std::chrono::steady_clock::now();
    testing::FacadeScene scene = testing::GenerateFacadeScene({.points = 1'000'000, .stations = 3, .noise = 0.007});
    const double gen = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string name = "facade 1000000 points, 3 station(s), noise 0.5 eps_res";
    auto ours = RunScene(name, baseline ? scene.cloud : std::move(scene.cloud), scene.label, o, gen, kFacadeTruth);
    if (!ours) return 1;
    if (baseline && !RunBaseline(name, scene.cloud, scene.label, o, kFacadeTruth, *ours)) return 1;
  }
  std::vector<std::string> scenes = {"facade", "street"};
  if (auto sc = flags->Get("scenes")) {
    scenes.clear();
    std::size_t pos = 0;
    while (pos <= sc->size()) {
      const std::size_t comma = sc->find(',', pos);
      scenes.push_back(sc->substr(pos, comma == std::string::npos ? std::string::npos : comma - pos));
      if (scenes.back() != "facade" && scenes.back() != "street") {
        std::fprintf(stderr, "symscan-bench: --scenes takes facade and/or street, not '%s'\n", scenes.back().c_str());
        return 2;
      }
      if (comma == std::string::npos) break;
      pos = comma + 1;
    }
  }
  for (const std::string& kind : scenes) {
    std::vector<double> totals;
    for (std::size_t n : sizes) {
      const auto t0 = std::chrono::steady_clock::now();
      testing::FacadeScene scene;
      std::string name;
      if (kind == "facade") {
        // Larger scans cover a larger facade at the same density; three scanner stations
        // along it (a registered terrestrial campaign).
        const double grow = std::sqrt(static_cast<double>(n) / 1.0e6);
        scene = testing::GenerateFacadeScene({.points = n, .floors = std::max(4, static_cast<int>(4 * grow)),
                                              .windows_per_floor = std::max(6, static_cast<int>(6 * grow)),
                                              .stations = stations});
        name = "facade " + std::to_string(n) + " points, " + std::to_string(stations) + " station(s)";
      } else {
        // A city block: a street of buildings of three designs, one per 500k points (2 at 1M,
        // 16 at 8M, so the density stays the same), two scanner stations per building.
        const int buildings = std::max(2, static_cast<int>(std::lround(static_cast<double>(n) / 5e5)));
        scene = testing::GenerateStreetScene({.points = n, .buildings = buildings, .stations = 2 * buildings});
        name = "city block " + std::to_string(n) + " points, " + std::to_string(buildings) + " buildings";
      }
      const double gen = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      // The baseline runs at the smallest size only (at 8M points it would take most of an hour).
      const bool with_baseline = baseline && n == *std::min_element(sizes.begin(), sizes.end());
      auto r = RunScene(name, with_baseline ? scene.cloud : std::move(scene.cloud), scene.label, o, gen, kFacadeTruth);
      if (!r) return 1;
      if (with_baseline && !RunBaseline(name, scene.cloud, scene.label, o, kFacadeTruth, *r)) return 1;
      totals.push_back(Total(r->result, 0));  // generation is not part of the measured pipeline
    }
    if (sizes.size() >= 2) {
      const double e = std::log(totals.back() / totals[totals.size() - 2]) /
                       std::log(static_cast<double>(sizes.back()) / static_cast<double>(sizes[sizes.size() - 2]));
      std::printf("== %s: scaling exponent between %zu and %zu points (features + detection): %.2f (1 = linear)\n",
                  kind.c_str(), sizes[sizes.size() - 2], sizes.back(), e);
    }
  }
  for (const std::string& file : flags->positional()) {
    const auto t0 = std::chrono::steady_clock::now();
    auto scan = ReadScan(file);
    const double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!scan.ok()) {
      std::printf("== %s: %s\n", file.c_str(), scan.status().ToString().c_str());
      continue;
    }
    auto r = RunDetect(std::move(scan).value(), o);
    if (!r.ok()) {
      std::printf("== %s: %s\n", file.c_str(), r.status().ToString().c_str());
      continue;
    }
    PrintRun(file.c_str(), *r, read_s);
  }
  return 0;
}

}  // namespace symscan::bench
