// symscan-bench tiles: tiled detection (--tile-size) against one untiled run on the same
// generated city block (a street of buildings, tests/support/facade_scene.h), scored the
// same way from each run's published output (result.json + labels.ply):
//  - recall / precision by labels: a detected instance counts for the labelled element most
//    of its points lie on (as `symscan-bench detect`);
//  - geometric precision: an instance is correct when its transform carries the urshape onto
//    the points it claims (>= 80% of its points within 3 eps_res of the mapped urshape);
//  - elements counted twice: elements that two instances both claim as their majority;
//  - split types: element types (design, type) whose instances fall into more than one
//    symmetry (each window type should be one symmetry across the tiles).
// Given a scan file instead (a real scan, no ground truth), geometric precision and the labelled
// share only. Also prints the wall time of each run, the tiles' and the merge's share, and peak memory.
// With --server-replicas K and --store postgresql://..., the tiled run is a job on K
// symscan-server replicas sharing the store and a data directory, submitted over loopback.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/io/json.h"
#include "engine/io/ply_writer.h"
#include "engine/io/read_scan.h"
#include "engine/pipeline/peak_memory.h"
#include "engine/pipeline/run_job.h"
#include "engine/spatial/kd_tree.h"
#include "tests/bench/flags.h"
#include "tests/bench/tiles_bench_server.h"
#include "tests/support/facade_scene.h"

namespace symscan::bench {
namespace {

struct Score {
  double recall = -1, precision = -1, geometric = 0, labelled = 0;
  std::size_t symmetries = 0, instances = 0, wrong = 0, twice = 0, split_types = 0, types = 0;
};

StatusOr<Json> ReadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) return NotFoundError("cannot open " + path);
  std::stringstream s;
  s << in.rdbuf();
  Json j = Json::parse(s.str(), nullptr, false);
  if (j.is_discarded()) return DataLossError(path + " is not JSON");
  return j;
}

// Scores the output in `dir`; against the scene's ground truth when there is one (a real scan
// has none: geometric precision and the labelled share only).
StatusOr<Score> ScoreOutput(const std::string& dir, const testing::FacadeScene* truth) {
  static const testing::FacadeScene kNone;
  const testing::FacadeScene& scene = truth ? *truth : kNone;
  SYMSCAN_ASSIGN_OR_RETURN(Json j, ReadJson(dir + "/result.json"));
  ReadOptions ro;
  ro.keep_extra_properties = true;
  ro.origin = Eigen::Vector3d(j["input"]["origin"][0].get<double>(), j["input"]["origin"][1].get<double>(),
                              j["input"]["origin"][2].get<double>());
  SYMSCAN_ASSIGN_OR_RETURN(ScanData labels, ReadScan(dir + "/labels.ply", ro));
  const std::vector<float>* sym = nullptr;
  const std::vector<float>* inst = nullptr;
  for (const auto& [n, v] : labels.extra_properties) {
    if (n == "scalar_symmetry") sym = &v;
    if (n == "scalar_instance") inst = &v;
  }
  if (!sym || !inst || (truth && labels.cloud.size() != scene.label.size()))
    return DataLossError(dir + "/labels.ply does not match the scene");
  const std::size_t n = labels.cloud.size();
  const double tol = 3 * j["parameters"]["epsilon_res"].get<double>();
  // Per instance: its points.
  std::map<std::pair<int, int>, std::vector<std::uint32_t>> members;
  for (std::size_t p = 0; p < n; ++p)
    if ((*sym)[p] >= 0) members[{static_cast<int>((*sym)[p]), static_cast<int>((*inst)[p])}].push_back(static_cast<std::uint32_t>(p));
  Score sc;
  sc.symmetries = j["symmetries"].size();
  std::size_t relevant = 0, labelled = 0, pure = 0;
  if (truth)
    for (std::size_t p = 0; p < n; ++p) relevant += scene.label[p] >= 0 ? 1 : 0;
  std::map<int, int> element_claims;                 // element -> instances with it as majority
  std::map<std::pair<int, int>, std::set<int>> type_symmetries;  // (design, type) -> symmetries
  std::size_t correct = 0;
  for (std::size_t s = 0; s < j["symmetries"].size(); ++s) {
    const Json& js = j["symmetries"][s];
    SYMSCAN_ASSIGN_OR_RETURN(ScanData u, ReadScan(dir + "/" + js["urshape_file"].get<std::string>(), ro));
    const KdTree utree(u.cloud.positions);
    for (std::size_t i = 0; i < js["instances"].size(); ++i) {
      ++sc.instances;
      const auto it = members.find({static_cast<int>(s), static_cast<int>(i)});
      if (it == members.end()) continue;
      std::map<int, std::size_t> hist;
      for (auto p : it->second) {
        ++labelled;
        if (truth && scene.label[p] >= 0) ++hist[scene.label[p]];
      }
      int best = -1;
      std::size_t best_n = 0;
      for (const auto& [e, c] : hist)
        if (c > best_n) best = e, best_n = c;
      pure += best_n;
      if (best >= 0 && 2 * best_n >= it->second.size()) {
        ++element_claims[best];
        const auto& el = scene.elements[best];
        type_symmetries[{el.design, static_cast<int>(el.type)}].insert(static_cast<int>(s));
      }
      // Geometric: T^-1 carries each claimed point back onto the urshape.
      const Json& m = js["instances"][i]["transform_local"];
      Eigen::Matrix4d t;
      for (int k = 0; k < 16; ++k) t(k / 4, k % 4) = m[k].get<double>();
      const Eigen::Matrix4d inv = t.inverse();
      std::vector<Neighbor> nb;
      std::size_t hit = 0;
      for (auto p : it->second) {
        const Eigen::Vector3d q = (inv * labels.cloud.positions[p].cast<double>().homogeneous()).head<3>();
        utree.Knn(q.cast<float>(), 1, nb, static_cast<float>(tol));
        hit += nb.empty() ? 0 : 1;
      }
      if (static_cast<double>(hit) >= 0.8 * static_cast<double>(it->second.size())) ++correct;
    }
  }
  if (truth) {
    sc.recall = relevant ? static_cast<double>(pure) / static_cast<double>(relevant) : 0.0;
    sc.precision = labelled ? static_cast<double>(pure) / static_cast<double>(labelled) : 0.0;
  }
  sc.labelled = n ? static_cast<double>(labelled) / static_cast<double>(n) : 0.0;
  const std::size_t claimed = members.size();
  sc.geometric = claimed ? static_cast<double>(correct) / static_cast<double>(claimed) : 0.0;
  sc.wrong = claimed - correct;
  for (const auto& [e, c] : element_claims) sc.twice += c > 1 ? 1 : 0;
  sc.types = type_symmetries.size();
  for (const auto& [t, ss] : type_symmetries) sc.split_types += ss.size() > 1 ? 1 : 0;
  return sc;
}

void Print(const char* name, const Score& s, double wall_s) {
  if (s.recall < 0) {
    std::printf("  %-34s geometric precision %.4f (%zu wrong)  labelled %.4f  %3zu symmetries %5zu instances  wall %.1f s\n", name,
                s.geometric, s.wrong, s.labelled, s.symmetries, s.instances, wall_s);
    return;
  }
  std::printf("  %-34s recall %.4f  precision %.4f  geometric precision %.4f (%zu wrong)  labelled %.4f  %3zu symmetries %5zu "
              "instances  elements counted twice %zu  split types %zu of %zu  wall %.1f s\n",
              name, s.recall, s.precision, s.geometric, s.wrong, s.labelled, s.symmetries, s.instances, s.twice, s.split_types,
              s.types, wall_s);
}

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int RunTilesBench(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, {"points", "buildings", "tile-size", "tile-overlap", "label-tolerance-feat", "seed", "threads", "server-replicas", "store",
                             "workdir"}, {"keep"});
  if (!flags.ok()) {
    std::fprintf(stderr, "symscan-bench tiles: %s\n", flags.status().ToString().c_str());
    return 2;
  }
  auto points = flags->GetInt("points", 1000, 100'000'000);
  auto buildings = flags->GetInt("buildings", 1, 100);
  auto tile = flags->GetDouble("tile-size");
  auto seed = flags->GetInt("seed", 0, 1'000'000);
  auto threads = flags->GetInt("threads", 0, 1024);
  auto replicas = flags->GetInt("server-replicas", 0, 16);
  auto overlap = flags->GetDouble("tile-overlap");
  auto label_tol = flags->GetDouble("label-tolerance-feat");
  if (!points.ok() || !buildings.ok() || !tile.ok() || !seed.ok() || !threads.ok() || !replicas.ok() || !overlap.ok() ||
      !label_tol.ok()) {
    std::fprintf(stderr, "symscan-bench tiles: bad flag value\n");
    return 2;
  }
  testing::StreetOptions so;
  so.points = static_cast<std::size_t>(points->value_or(8'000'000));
  so.buildings = static_cast<int>(buildings->value_or(5));
  so.stations = 2 * so.buildings;
  so.seed = static_cast<std::uint64_t>(seed->value_or(1));
  const double tile_size = tile->value_or(0);
  const std::string work = flags->Get("workdir").value_or(
      (std::filesystem::temp_directory_path() / ("symscan-bench-tiles-" + std::to_string(::getpid()))).string());
  std::filesystem::create_directories(work);
  // A real scan given as a file (no ground truth), or the generated city block.
  testing::FacadeScene scene;
  std::string input;
  Bounds b;
  if (!flags->positional().empty()) {
    input = flags->positional()[0];
    auto scan = ReadScan(input);
    if (!scan.ok()) {
      std::fprintf(stderr, "symscan-bench tiles: %s\n", scan.status().ToString().c_str());
      return 1;
    }
    b = ComputeBounds(scan->cloud.positions);
    std::printf("== tiles: %s, %zu points (no ground truth)\n", input.c_str(), scan->cloud.size());
  } else {
    std::printf("== tiles: city block, %zu points, %d buildings (seed %llu)\n", so.points, so.buildings,
                static_cast<unsigned long long>(so.seed));
    scene = testing::GenerateStreetScene(so);
    input = work + "/street.ply";
    if (Status st = WritePly(input, scene.cloud); !st.ok()) {
      std::fprintf(stderr, "symscan-bench tiles: %s\n", st.ToString().c_str());
      return 1;
    }
    b = ComputeBounds(scene.cloud.positions);
  }
  const testing::FacadeScene* truth = flags->positional().empty() ? &scene : nullptr;
  // Default: about 8 tiles along the longest horizontal axis.
  const double size = tile_size > 0 ? tile_size : std::max<double>(std::max(b.extent().x(), b.extent().y()) / 8.0, 1e-6);
  JobSpec spec;
  spec.detect.features.threads = static_cast<int>(threads->value_or(0));
  const auto t0 = std::chrono::steady_clock::now();
  if (Status st = RunJob(input, spec, work + "/untiled").status(); !st.ok()) {
    std::fprintf(stderr, "untiled: %s\n", st.ToString().c_str());
    return 1;
  }
  const double untiled_s = Since(t0);
  const double untiled_mb = PeakMemoryMb();
  spec.tiling.size = size;
  if (*overlap) spec.tiling.overlap = **overlap;
  if (*label_tol) spec.merge.label_tolerance_feat = **label_tol;
  if ((*overlap || *label_tol) && replicas->value_or(0) > 0) {
    std::fprintf(stderr, "symscan-bench tiles: --tile-overlap and --label-tolerance-feat are in-process settings\n");
    return 2;
  }
  std::string tiled_dir = work + "/tiled";
  double tiled_s = 0;
  std::string mode = "tiled, in-process";
  if (replicas->value_or(0) > 0) {
    mode = "tiled, " + std::to_string(*replicas.value()) + " server replicas";
    auto r = RunTiledOnServers(input, size, static_cast<int>(*replicas.value()), flags->Get("store").value_or(""), work,
                               static_cast<int>(threads->value_or(0)));
    if (!r.ok()) {
      std::fprintf(stderr, "tiled on servers: %s\n", r.status().ToString().c_str());
      return 1;
    }
    tiled_dir = r->result_dir;
    tiled_s = r->wall_s;
    std::printf("%s", r->report.c_str());
  } else {
    const auto t1 = std::chrono::steady_clock::now();
    if (Status st = RunJob(input, spec, tiled_dir).status(); !st.ok()) {
      std::fprintf(stderr, "tiled: %s\n", st.ToString().c_str());
      return 1;
    }
    tiled_s = Since(t1);
  }
  auto us = ScoreOutput(work + "/untiled", truth);
  auto ts = ScoreOutput(tiled_dir, truth);
  if (!us.ok() || !ts.ok()) {
    std::fprintf(stderr, "scoring: %s %s\n", us.status().ToString().c_str(), ts.status().ToString().c_str());
    return 1;
  }
  auto tj = ReadJson(tiled_dir + "/result.json");
  if (!tj.ok()) return 1;
  const Json& tiles = (*tj)["tiles"];
  std::printf("  tiles: %zu (grid %d x %d x %d), tile size %.3g, overlap %.3g; tiles' detection %.1f s summed, merge %.2f s "
              "(%zu tile symmetries, %zu tile instances, %zu duplicates, %zu joins)\n",
              tiles["count"].get<std::size_t>(), tiles["grid"][0].get<int>(), tiles["grid"][1].get<int>(),
              tiles["grid"][2].get<int>(), size, tiles["overlap"].get<double>(), (*tj)["timings_s"]["total"].get<double>() - (*tj)["timings_s"]["merge_tiles"].get<double>() -
                  (*tj)["timings_s"]["read"].get<double>(),
              tiles["merge"]["seconds"].get<double>(), tiles["merge"]["tile_symmetries"].get<std::size_t>(),
              tiles["merge"]["tile_instances"].get<std::size_t>(), tiles["merge"]["duplicates"].get<std::size_t>(),
              tiles["merge"]["joins"].get<std::size_t>());
  Print("untiled", *us, untiled_s);
  Print(mode.c_str(), *ts, tiled_s);
  if (truth) std::printf("  recall tiled - untiled %+.4f; ", ts->recall - us->recall);
  std::printf("  geometric precision tiled - untiled %+.4f; labelled tiled - untiled %+.4f; peak RSS %.0f MiB (untiled run %.0f)\n",
              ts->geometric - us->geometric, ts->labelled - us->labelled, PeakMemoryMb(), untiled_mb);
  if (!flags->Has("keep")) std::filesystem::remove_all(work);
  return 0;
}

}  // namespace symscan::bench
