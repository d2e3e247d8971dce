// symscan-bench poisson: the Poisson-disc subsample (engine/preprocess/poisson_disc_subsample)
// against the plain greedy it replaces (tests/support/reference_poisson_disc), on the city-block
// scene in the pipeline's Z order, at the two radii detection uses: the validation index's
// 3 eps_res and the line seeds' eps_feat (5 eps_res). One thread, as both run.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tests/bench/flags.h"
#include "engine/pipeline/peak_memory.h"
#include "engine/preprocess/estimate_sampling.h"
#include "engine/preprocess/poisson_disc_subsample.h"
#include "engine/spatial/kd_tree.h"
#include "engine/spatial/morton_order.h"
#include "tests/bench/timing.h"
#include "tests/support/facade_scene.h"
#include "tests/support/reference_poisson_disc.h"

namespace symscan::bench {

int RunPoissonBench(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, {"points", "repeat"}, {});
  if (!flags.ok()) {
    std::fprintf(stderr, "symscan-bench: %s\n", flags.status().ToString().c_str());
    return 2;
  }
  const auto points = flags->GetInt("points", 1000, 100'000'000);
  const auto repeat_flag = flags->GetInt("repeat", 1, 50);
  if (!points.ok() || !repeat_flag.ok()) {
    std::fprintf(stderr, "symscan-bench: bad numeric option\n");
    return 2;
  }
  const std::size_t n = points->value_or(8'000'000);
  const int repeat = static_cast<int>(repeat_flag->value_or(3));
  const int buildings = std::max(2, static_cast<int>(std::lround(static_cast<double>(n) / 5e5)));
  std::printf("== symscan-bench poisson: city block, %zu points, %d buildings, median of %d runs\n", n, buildings, repeat);
  testing::FacadeScene scene = testing::GenerateStreetScene({.points = n, .buildings = buildings, .stations = 2 * buildings});
  std::vector<Eigen::Vector3f>& pos = scene.cloud.positions;
  const double cell = std::max(static_cast<double>(ComputeBounds(pos).diagonal()) / 2.0e6, 1e-6);
  const std::vector<std::uint32_t> order = MortonOrder(pos, cell);
  std::vector<Eigen::Vector3f> sorted(pos.size());
  for (std::size_t i = 0; i < pos.size(); ++i) sorted[i] = pos[order[i]];
  double eps_res = 0;
  {
    PointCloud c;
    c.positions = sorted;
    KdTree tree(c.positions);
    auto est = EstimateSampling(c, tree);
    if (!est.ok()) {
      std::fprintf(stderr, "symscan-bench: %s\n", est.status().ToString().c_str());
      return 1;
    }
    auto choice = ChooseEpsilonRes(*est, std::nullopt, SpacingStatistic::kAuto);  // as `symscan detect` chooses it
    if (!choice.ok()) {
      std::fprintf(stderr, "symscan-bench: %s\n", choice.status().ToString().c_str());
      return 1;
    }
    eps_res = choice->value;
  }
  std::printf("  eps_res %.5g, peak RSS %.0f MiB\n", eps_res, PeakMemoryMb());
  int failures = 0;
  for (const auto& [what, radius] : {std::pair<const char*, double>{"validation index, 3 eps_res", 3 * eps_res},
                                     std::pair<const char*, double>{"line seeds, eps_feat", 5 * eps_res}}) {
    std::vector<double> ours, base;
    std::vector<std::uint32_t> a, b;
    for (int r = 0; r < repeat; ++r) {
      base.push_back(Seconds([&] { b = testing::ReferencePoissonDisc(sorted, radius, 1); }));
      ours.push_back(Seconds([&] { a = *PoissonDiscSubsample(sorted, {.radius = radius, .seed = 1}); }));
    }
    const double mo = Median(ours), mb = Median(base);
    std::printf("  %-28s r %.4g: plain greedy %.3f s | ours %.3f s | speed-up %.2fx | kept %zu, %s\n", what, radius, mb, mo,
                mb / mo, a.size(), a == b ? "same subset" : "DIFFERENT SUBSET");
    failures += a == b ? 0 : 1;
  }
  std::printf("  peak RSS %.0f MiB\n", PeakMemoryMb());
  return failures == 0 ? 0 : 1;
}

}  // namespace symscan::bench
