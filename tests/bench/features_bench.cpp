// Benchmark of the features stage (issue: engine foundations): our normals vs PCL's
// NormalEstimationOMP on the same cloud and k, and seconds per stage of RunFeatures.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>
#include <filesystem>

#include "tests/bench/flags.h"
#include "engine/core/threading.h"
#include "engine/io/ply_writer.h"
#include "engine/io/read_scan.h"
#include "engine/pipeline/features_output.h"
#include "engine/pipeline/features_pipeline.h"
#include "engine/pipeline/peak_memory.h"
#include "engine/preprocess/estimate_normals.h"
#include "engine/preprocess/estimate_sampling.h"
#include "engine/spatial/kd_tree.h"
#include "engine/spatial/morton_order.h"
#include "tests/bench/pcl_baselines.h"
#include "tests/bench/timing.h"
#include "tests/support/facade_scene.h"
#include "tests/support/glyph_plate.h"

namespace symscan::bench {
namespace {

void PrintStages(const FeaturesResult& r, double read_s) {
  double total = read_s;
  if (read_s > 0) std::printf("    %-22s %8.3f s\n", "read", read_s);
  for (const auto& t : r.timings) {
    std::printf("    %-22s %8.3f s\n", t.stage.c_str(), t.seconds);
    total += t.seconds;
  }
  std::printf("    %-22s %8.3f s\n", "TOTAL", total);
  std::printf("    points %zu, eps_res %.5g (%s), line samples %zu, clusters %zu, bases %zu, peak RSS %.0f MiB\n",
              r.cloud.size(), r.epsilon_res.value, r.epsilon_res.derivation.c_str(), r.lines.size(),
              r.graph.clusters.size(), r.bases.size(), PeakMemoryMb());
}

}  // namespace

int RunFeaturesBench(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, {"points", "threads", "k", "repeat", "out"}, {});
  if (!flags.ok()) {
    std::fprintf(stderr, "symscan-bench: %s\n", flags.status().ToString().c_str());
    return 2;
  }
  const auto points = flags->GetInt("points", 1000, 100'000'000);
  const auto threads_flag = flags->GetInt("threads", 0, 1024);
  const auto kflag = flags->GetInt("k", 3, 200);
  const auto repeat_flag = flags->GetInt("repeat", 1, 50);
  if (!points.ok() || !threads_flag.ok() || !kflag.ok() || !repeat_flag.ok()) {
    std::fprintf(stderr, "symscan-bench: bad numeric option\n");
    return 2;
  }
  const std::size_t n = points->value_or(1'000'000);
  const int threads = static_cast<int>(threads_flag->value_or(0)) == 0 ? HardwareThreads() : static_cast<int>(**threads_flag);
  const int k = static_cast<int>(kflag->value_or(16));
  const int repeat = static_cast<int>(repeat_flag->value_or(3));
  GlobalThreadLimit limit(threads);

  std::printf("== symscan-bench features: facade scene, %zu points, %d threads, k = %d, median of %d runs\n", n, threads, k, repeat);
  PointCloud facade;
  const double gen_s = Seconds([&] { facade = testing::GenerateFacade({.points = n}); });
  std::printf("  generated in %.2f s (peak RSS %.0f MiB)\n", gen_s, PeakMemoryMb());

  // Normals: both sides include building their search structure.
  KdTree probe_tree(facade.positions);
  auto est = EstimateSampling(facade, probe_tree);
  const double sigma = 1.5 * (est.ok() ? est->spacing : 0.01);
  // Ours is timed as the pipeline runs it: Z-order the points, build the tree, estimate.
  // PCL gets the same cloud as given, and (second baseline) the same Z-ordered cloud.
  std::vector<double> ours, pcl, pcl_sorted;
  std::vector<Eigen::Vector3f> ours_n, pcl_n;
  std::vector<std::uint32_t> order;
  PointCloud sorted;
  for (int r = 0; r < repeat; ++r) {
    ours.push_back(Seconds([&] {
      const double cell = std::max(static_cast<double>(ComputeBounds(facade.positions).diagonal()) / 2.0e6, 1e-6);
      order = MortonOrder(facade.positions, cell);
      sorted.positions.resize(n);
      for (std::size_t i = 0; i < n; ++i) sorted.positions[i] = facade.positions[order[i]];
      KdTree tree(sorted.positions);
      ours_n = *EstimateNormals(sorted, tree, {.k_neighbors = k, .sigma = sigma});
    }));
    pcl.push_back(Seconds([&] { pcl_n = PclNormals(facade.positions, k, threads); }));
    pcl_sorted.push_back(Seconds([&] { (void)PclNormals(sorted.positions, k, threads); }));
  }
  std::size_t agree = 0;
  for (std::size_t i = 0; i < n; ++i) agree += std::fabs(ours_n[i].dot(pcl_n[order[i]])) > 0.966f ? 1 : 0;  // within 15 deg
  const double mo = Median(ours), mp = Median(pcl), mps = Median(pcl_sorted);
  std::printf("  normals (k=%d)  ours %.3f s | PCL NormalEstimationOMP %.3f s | ours/PCL = %.2fx (target <= 1.5x)\n", k, mo, mp, mo / mp);
  std::printf("                  PCL on our Z-ordered cloud %.3f s | ours/PCL(sorted) = %.2fx\n", mps, mo / mps);
  std::printf("  normals agreeing with PCL within 15 deg: %.1f %%\n", 100.0 * static_cast<double>(agree) / static_cast<double>(n));
  std::printf("  peak RSS after normals: %.0f MiB\n", PeakMemoryMb());

  std::vector<double> totals;
  FeaturesResult last;
  for (int r = 0; r < repeat; ++r) {
    ScanData in;
    in.cloud = facade;
    FeaturesOptions fo;
    fo.threads = threads;
    double t = 0;
    auto res = RunFeatures(std::move(in), fo);
    if (!res.ok()) {
      std::fprintf(stderr, "RunFeatures failed: %s\n", res.status().ToString().c_str());
      return 1;
    }
    for (const auto& s : res->timings) t += s.seconds;
    totals.push_back(t);
    last = std::move(res).value();
  }
  std::printf("  features stage on the facade (last run; median total of %d runs = %.3f s; target <= 10 s):\n", repeat, Median(totals));
  PrintStages(last, 0);
  if (auto out = flags->Get("out")) (void)WriteFeaturesOutput(*out + "/facade", last, {.input_path = "generated:facade", .format = "synthetic", .input_points = n});

  for (const std::string& file : flags->positional()) {
    std::printf("== %s\n", file.c_str());
    ScanData scan;
    const double read_s = Seconds([&] {
      auto s = ReadScan(file);
      if (!s.ok()) {
        std::printf("  read failed: %s\n", s.status().ToString().c_str());
        return;
      }
      scan = std::move(s).value();
    });
    if (scan.cloud.empty() && !scan.mesh) continue;
    FeaturesOutputInfo info{file, scan.format, scan.cloud.size(), scan.dropped_non_finite, read_s};
    FeaturesOptions fo;
    fo.threads = threads;
    auto res = RunFeatures(std::move(scan), fo);
    if (!res.ok()) {
      std::printf("  features failed: %s\n", res.status().ToString().c_str());
      continue;
    }
    PrintStages(*res, read_s);
    if (auto out = flags->Get("out")) {
      const std::string stem = std::filesystem::path(file).stem().string();
      (void)WriteFeaturesOutput(*out + "/" + stem, *res, info);
    }
  }
  return 0;
}

int RunGenerate(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, {"points", "noise", "seed", "out", "stations", "floors", "bays", "buildings"}, {});
  if (!flags.ok() || flags->positional().size() != 1 || !flags->Get("out") ||
      (flags->positional()[0] != "facade" && flags->positional()[0] != "glyphs" && flags->positional()[0] != "street")) {
    std::fprintf(stderr, "usage: symscan-bench generate facade|street|glyphs --out FILE.ply [--points N] [--noise M] [--seed S] [--stations K] [--floors F] [--bays B] [--buildings N]\n");
    return 2;
  }
  if (flags->positional()[0] == "glyphs") {
    testing::GlyphPlateOptions go;
    auto noise = flags->GetDouble("noise");
    auto seed = flags->GetInt("seed", 0, INT64_MAX);
    if (!noise.ok() || !seed.ok()) return 2;
    if (*noise) go.noise = **noise;
    if (*seed) go.seed = static_cast<std::uint64_t>(**seed);
    const testing::GlyphPlate plate = testing::GenerateGlyphPlate(go);
    std::vector<std::int32_t> label(plate.label.begin(), plate.label.end());
    PointCloud c = plate.cloud;
    if (Status st = WritePly(*flags->Get("out"), c, {{"instance", label}}); !st.ok()) {
      std::fprintf(stderr, "symscan-bench: %s\n", st.ToString().c_str());
      return 1;
    }
    return 0;
  }
  testing::FacadeOptions fo;
  auto pts = flags->GetInt("points", 1000, 200'000'000);
  auto noise = flags->GetDouble("noise");
  auto seed = flags->GetInt("seed", 0, INT64_MAX);
  auto stations = flags->GetInt("stations", 1, 64);
  auto floors = flags->GetInt("floors", 1, 200);
  auto bays = flags->GetInt("bays", 1, 1000);
  if (!pts.ok() || !noise.ok() || !seed.ok() || !stations.ok() || !floors.ok() || !bays.ok()) {
    std::fprintf(stderr, "symscan-bench: bad numeric option\n");
    return 2;
  }
  if (*pts) fo.points = static_cast<std::size_t>(**pts);
  if (*noise) fo.noise = **noise;
  if (*seed) fo.seed = static_cast<std::uint64_t>(**seed);
  if (*stations) fo.stations = static_cast<int>(**stations);
  if (*floors) fo.floors = static_cast<int>(**floors);
  if (*bays) fo.windows_per_floor = static_cast<int>(**bays);
  auto buildings = flags->GetInt("buildings", 1, 1000);
  if (!buildings.ok()) {
    std::fprintf(stderr, "symscan-bench: bad --buildings\n");
    return 2;
  }
  testing::FacadeScene scene;
  if (flags->positional()[0] == "street") {
    testing::StreetOptions so;
    so.points = fo.points;
    so.noise = fo.noise;
    so.seed = fo.seed;
    if (*buildings) so.buildings = static_cast<int>(**buildings);
    so.stations = *stations ? static_cast<int>(**stations) : 2 * so.buildings;
    scene = testing::GenerateStreetScene(so);
  } else {
    scene = testing::GenerateFacadeScene(fo);
  }
  const PointCloud& c = scene.cloud;
  std::vector<std::string> comments;
  if (c.scanner_position) {
    const Eigen::Vector3d s = *c.scanner_position;
    char comment[160];
    std::snprintf(comment, sizeof comment, "scanner %.6f %.6f %.6f", s.x(), s.y(), s.z());
    comments.push_back(comment);
  }
  // Ground truth as a scalar field: the element (window, door, ...) index, -1 for the wall.
  std::vector<std::int32_t> label(scene.label.begin(), scene.label.end());
  if (Status st = WritePly(*flags->Get("out"), c, {{"element", label}}, {.comments = comments}); !st.ok()) {
    std::fprintf(stderr, "symscan-bench: %s\n", st.ToString().c_str());
    return 1;
  }
  return 0;
}

}  // namespace symscan::bench
