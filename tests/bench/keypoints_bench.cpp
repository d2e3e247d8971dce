// symscan-bench keypoints: keypoint repeatability under noise (thesis 3.4.1), ours against PCL's
// HarrisKeypoint3D, ISSKeypoint3D and SIFTKeypoint (on curvature) on the same clouds, in one run.
//
// Per scan: copy B is copy A with uniform noise of +-0.5 % of the longest bounding-box side
// along the normal and the normals perturbed by +-0.05 per component. A keypoint of A is
// repeated when B has one within sigma / 2 whose scale differs by less than one octave (for the
// single-scale PCL detectors: within sigma_mid / 2, sigma_mid = our middle scale, which is also
// their radius; SIFT has scales of its own, checked as ours). Harris is cut to our count on A (it
// ranks by response); ISS and SIFT have no response and keep their own counts, printed beside. Prints medians of wall time and the peak memory.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "engine/core/threading.h"
#include "engine/io/read_scan.h"
#include "engine/keypoints/slippage_keypoints.h"
#include "engine/pipeline/peak_memory.h"
#include "engine/preprocess/estimate_normals.h"
#include "engine/preprocess/estimate_sampling.h"
#include "engine/preprocess/orient_normals.h"
#include "engine/preprocess/sample_mesh.h"
#include "engine/spatial/kd_tree.h"
#include "tests/bench/flags.h"
#include "tests/bench/pcl_baselines.h"

namespace symscan::bench {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Detected {
  std::vector<Eigen::Vector3f> at;
  std::vector<float> scale;  // empty: one scale for all
  double seconds = 0;
};

// Fraction of `a` repeated in `b` (positions of `b` already in `a`'s frame).
double Repeatability(const Detected& a, const Detected& b, double fixed_sigma) {
  if (a.at.empty()) return 0;
  int repeated = 0;
  for (std::size_t i = 0; i < a.at.size(); ++i) {
    const double sa = a.scale.empty() ? fixed_sigma : a.scale[i];
    for (std::size_t j = 0; j < b.at.size(); ++j) {
      const double sb = b.scale.empty() ? fixed_sigma : b.scale[j];
      if ((a.at[i] - b.at[j]).norm() < 0.5 * sa && std::abs(std::log2(sb / sa)) < 1) {
        ++repeated;
        break;
      }
    }
  }
  return static_cast<double>(repeated) / a.at.size();
}

StatusOr<PointCloud> LoadCloud(const std::string& path, std::size_t max_points) {
  SYMSCAN_ASSIGN_OR_RETURN(ScanData scan, ReadScan(path, {}));
  PointCloud c = std::move(scan.cloud);
  if (scan.mesh && !scan.mesh->faces.empty()) {
    SYMSCAN_ASSIGN_OR_RETURN(MeshSampling s, SampleMesh(*scan.mesh, {}));
    c = std::move(s.cloud);
  }
  if (c.size() > max_points) {  // every k-th point: the clouds stay comparable in density
    const std::size_t step = (c.size() + max_points - 1) / max_points;
    PointCloud d;
    d.origin = c.origin;
    for (std::size_t i = 0; i < c.size(); i += step) {
      d.positions.push_back(c.positions[i]);
      if (c.has_normals()) d.normals.push_back(c.normals[i]);
    }
    c = std::move(d);
  }
  if (!c.has_normals()) {
    const KdTree tree(c.positions);
    SYMSCAN_ASSIGN_OR_RETURN(SamplingEstimate s, EstimateSampling(c, tree));
    NormalEstimationOptions no;
    no.sigma = 1.5 * s.spacing;
    SYMSCAN_ASSIGN_OR_RETURN(auto n, EstimateNormals(c, tree, no));
    SYMSCAN_ASSIGN_OR_RETURN(c.normals, OrientNormals(c, tree, std::move(n), NormalOrientationOptions{}));
  }
  return c;
}

}  // namespace

int RunKeypointsBench(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, {"max-points", "threads", "seed"}, {});
  if (!flags.ok()) {
    std::fprintf(stderr, "symscan-bench keypoints: %s\n", flags.status().ToString().c_str());
    return 2;
  }
  const auto max_points = flags->GetInt("max-points", 1000, 100'000'000);
  const auto threads_flag = flags->GetInt("threads", 1, 1024);
  const auto seed_flag = flags->GetInt("seed", 0, 1'000'000);
  if (!max_points.ok() || !threads_flag.ok() || !seed_flag.ok() || flags->positional().empty()) {
    std::fprintf(stderr, "usage: symscan-bench keypoints SCAN... [--max-points N] [--threads T] [--seed S]\n");
    return 2;
  }
  const int threads = static_cast<int>(threads_flag->value_or(2));
  const std::uint64_t seed = static_cast<std::uint64_t>(seed_flag->value_or(1));
  std::printf("== symscan-bench keypoints: repeatability under noise (thesis 3.4.1), %d threads\n", threads);
  std::printf("  %-28s %8s | %6s %6s %6s | %6s %6s | %6s %6s | %6s %6s | %8s\n", "scan", "points", "ours", "rep", "s", "harris",
              "rep", "iss", "rep", "sift", "rep", "ours/best");
  std::vector<double> ratios;
  for (const std::string& path : flags->positional()) {
    auto a = LoadCloud(path, static_cast<std::size_t>(max_points->value_or(300000)));
    if (!a.ok()) {
      std::fprintf(stderr, "  %s: %s\n", path.c_str(), a.status().ToString().c_str());
      return 1;
    }
    Eigen::Vector3f lo = a->positions[0], hi = lo;
    for (const auto& p : a->positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    const double side = (hi - lo).maxCoeff();
    PointCloud b = *a;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> offset(-0.005f * static_cast<float>(side), 0.005f * static_cast<float>(side)),
        tilt(-0.05f, 0.05f);
    for (std::size_t i = 0; i < b.size(); ++i) {
      b.positions[i] += offset(rng) * b.normals[i];
      b.normals[i] = (b.normals[i] + Eigen::Vector3f(tilt(rng), tilt(rng), tilt(rng))).normalized();
    }
    SlippageKeypointOptions o;
    o.seed = seed;
    Detected ours_a, ours_b;
    double sigma_mid = 0, sigma_min = 0;
    for (auto [cloud, out] : {std::pair{&*a, &ours_a}, std::pair{&b, &ours_b}}) {
      const auto t0 = Clock::now();
      StatusOr<KeypointResult> r = InternalError("not run");
      ThreadLimit(threads).Run([&] { r = DetectSlippageKeypoints(*cloud, o); });
      out->seconds = Since(t0);
      if (!r.ok()) {
        std::fprintf(stderr, "  %s: %s\n", path.c_str(), r.status().ToString().c_str());
        return 1;
      }
      for (const Keypoint& k : r->keypoints) {
        out->at.push_back(k.position);
        out->scale.push_back(k.scale);
      }
      if (cloud == &*a) {  // the scales of the clean copy
        sigma_mid = r->sigmas[r->sigmas.size() / 2];
        sigma_min = r->sigmas.front();
      }
    }
    const std::size_t count = ours_a.at.size();
    Detected harris_a, harris_b, iss_a, iss_b, sift_a, sift_b;
    for (auto [cloud, out] : {std::pair{&*a, &sift_a}, std::pair{&b, &sift_b}}) {
      const auto t0 = Clock::now();
      for (const auto& k : PclSiftCurvature(cloud->positions, sigma_min, threads)) {
        out->at.push_back(k.position);
        out->scale.push_back(k.scale);
      }
      out->seconds = Since(t0);
    }
    for (auto [cloud, h, i] : {std::tuple{&*a, &harris_a, &iss_a}, std::tuple{&b, &harris_b, &iss_b}}) {
      auto t0 = Clock::now();
      auto hk = PclHarris3D(cloud->positions, cloud->normals, sigma_mid, threads);
      h->seconds = Since(t0);
      for (std::size_t k = 0; k < hk.size() && k < std::max<std::size_t>(count, 1); ++k) h->at.push_back(hk[k].position);
      t0 = Clock::now();
      auto ik = PclIss3D(cloud->positions, cloud->normals, sigma_mid, threads);
      i->seconds = Since(t0);
      for (const auto& k : ik) i->at.push_back(k.position);
    }
    const double r_ours = Repeatability(ours_a, ours_b, sigma_mid);
    const double r_harris = Repeatability(harris_a, harris_b, sigma_mid);
    const double r_iss = Repeatability(iss_a, iss_b, sigma_mid);
    const double r_sift = Repeatability(sift_a, sift_b, sigma_mid);
    const double best = std::max({r_harris, r_iss, r_sift});
    const double ratio = best > 0 ? r_ours / best : 0;
    if (best > 0) ratios.push_back(ratio);  // no PCL detector repeated anything: no ratio
    std::string name = path.substr(path.find_last_of('/') + 1);
    std::printf("  %-28s %8zu | %6zu %6.2f %6.1f | %6zu %6.2f | %6zu %6.2f | %6zu %6.2f | %8.2f\n", name.c_str(), a->size(), count,
                r_ours, ours_a.seconds, harris_a.at.size(), r_harris, iss_a.at.size(), r_iss, sift_a.at.size(), r_sift, ratio);
    std::fflush(stdout);
  }
  std::sort(ratios.begin(), ratios.end());
  std::printf("  median ours / best PCL repeatability: %.2f over %zu scans (target >= 1.2); peak memory %.0f MiB\n",
              ratios.empty() ? 0.0 : ratios[ratios.size() / 2], ratios.size(), PeakMemoryMb());
  std::printf("  rep = share of A's keypoints repeated in noisy B; s = our detection time on A (seconds)\n");
  return 0;
}

}  // namespace symscan::bench
