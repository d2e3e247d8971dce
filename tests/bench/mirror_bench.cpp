// symscan-bench mirror: global mirror planes (FindGlobalReflections, with the features stage in
// front of it as `symscan detect` runs it) on single objects with known planes
// (tests/eval/single_objects.h), clean and with range noise of 0.2 % of the diagonal. The
// tuning set is chair, table and mug at poses 1-2; the held-out set is stool, vase and bracket
// at poses 101-102, which no default is chosen on. Per run: each true plane's error (angle,
// offset in % of the diagonal) against the nearest plane found, planes found, false planes
// (further than 1 degree or 0.5 % of the diagonal from every true one), seconds. Then
// per-set summaries and, for every FILE given, the planes found on it.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/bench/flags.h"
#include "engine/io/read_scan.h"
#include "engine/pipeline/features_pipeline.h"
#include "engine/spatial/kd_tree.h"
#include "engine/symmetry/global_reflections.h"
#include "tests/eval/scanner_simulation.h"
#include "tests/eval/single_objects.h"

namespace symscan::bench {
namespace {

constexpr double kMaxAngleDeg = 1.0;     // a true plane is found within this angle
constexpr double kMaxOffsetDiag = 0.005;  // and this offset, as a share of the diagonal

struct PlaneFound {
  Eigen::Vector3d normal;
  double offset = 0;  // scene frame
  const GlobalReflection* source = nullptr;
};

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::fabs(a.dot(b)))) * 180.0 / M_PI;
}

double OffsetError(const eval::TruePlane& t, const PlaneFound& f) {
  return std::fabs((t.normal.dot(f.normal) >= 0 ? f.offset : -f.offset) - t.offset);
}

struct Run {
  std::string name;
  std::size_t points = 0;
  std::vector<double> angle_err, offset_err;  // per true plane (or the axis), nearest found
  std::size_t found = 0, true_found = 0, truths = 0, false_planes = 0;
  double seconds = 0;
};

StatusOr<GlobalReflectionResult> Reflections(ScanData scan, const FeaturesOptions& fo, FeaturesResult& features) {
  SYMSCAN_ASSIGN_OR_RETURN(features, RunFeatures(std::move(scan), fo));
  const KdTree tree(features.cloud.positions);
  GlobalReflectionOptions go;
  go.seed = fo.seed;
  return FindGlobalReflections(features.cloud, tree, features.epsilon_res.value, features.sampling.noise, go);
}

bool RunObject(const eval::SingleObject& obj, const FeaturesOptions& fo, bool verbose, Run& run) {
  const eval::SimulatedScan scan = eval::SimulateScan(obj.mesh, obj.scanner);
  run.name = obj.name;
  run.points = scan.cloud.size();
  ScanData in;
  in.cloud = scan.cloud;
  FeaturesResult features;
  const auto t0 = std::chrono::steady_clock::now();
  auto r = Reflections(std::move(in), fo, features);
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!r.ok()) {
    std::fprintf(stderr, "%s: %s\n", obj.name.c_str(), r.status().ToString().c_str());
    return false;
  }
  std::vector<PlaneFound> found;
  for (const GlobalReflection& g : r->planes) found.push_back({g.normal, g.offset + g.normal.dot(features.cloud.origin), &g});
  run.found = found.size();
  const double diag = obj.diagonal;
  std::vector<char> matched(found.size(), 0);
  if (obj.axial) {
    // Every plane through the axis is true; the family itself is scored by its axis.
    run.truths = 1;
    double best_angle = 90, best_offset = 1;
    for (std::size_t k = 0; k < found.size(); ++k) {
      const PlaneFound& f = found[k];
      double angle, offset;
      if (f.source->axial) {
        angle = AngleDeg(f.source->axis_direction, obj.axis_direction);
        const Eigen::Vector3d p = f.source->axis_point + features.cloud.origin;
        offset = (p - obj.axis_point).cross(obj.axis_direction).norm() / diag;
      } else {
        angle = 90 - AngleDeg(f.normal, obj.axis_direction);
        offset = std::fabs(f.normal.dot(obj.axis_point) - f.offset) / diag;
      }
      const bool ok = angle <= kMaxAngleDeg && offset <= kMaxOffsetDiag;
      matched[k] = ok;
      if (angle + 100 * offset < best_angle + 100 * best_offset) best_angle = angle, best_offset = offset;
    }
    run.angle_err.push_back(best_angle);
    run.offset_err.push_back(100 * best_offset);
    run.true_found = best_angle <= kMaxAngleDeg && best_offset <= kMaxOffsetDiag ? 1 : 0;
  } else {
    run.truths = obj.planes.size();
    for (const eval::TruePlane& t : obj.planes) {
      double best_angle = 90, best_offset = 1;
      for (std::size_t k = 0; k < found.size(); ++k) {
        const double angle = AngleDeg(t.normal, found[k].normal), offset = OffsetError(t, found[k]) / diag;
        if (angle <= kMaxAngleDeg && offset <= kMaxOffsetDiag) matched[k] = 1;
        if (angle + 100 * offset < best_angle + 100 * best_offset) best_angle = angle, best_offset = offset;
      }
      run.angle_err.push_back(best_angle);
      run.offset_err.push_back(100 * best_offset);
      run.true_found += best_angle <= kMaxAngleDeg && best_offset <= kMaxOffsetDiag ? 1 : 0;
    }
  }
  for (char m : matched) run.false_planes += m ? 0 : 1;
  if (verbose) {
    for (std::size_t k = 0; k < found.size(); ++k) {
      const GlobalReflection& g = *found[k].source;
      std::printf("    %s normal (%.3f %.3f %.3f) support %.3f rms %.3g slide %.3g pin %.3g centre %.4f%s\n", matched[k] ? "true " : "FALSE",
                  g.normal.x(), g.normal.y(), g.normal.z(), g.support, g.rms, g.slide, g.pin, g.centre_distance, g.axial ? " axial" : "");
    }
  }
  return true;
}

std::vector<std::uint64_t> Numbers(const std::string& s) {
  std::vector<std::uint64_t> out;
  for (std::size_t pos = 0; pos < s.size();) {
    const std::size_t comma = s.find(',', pos);
    out.push_back(std::stoull(s.substr(pos, comma - pos)));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}

void PrintRun(const std::string& set, const Run& r) {
  std::string errors;
  char buf[64];
  for (std::size_t k = 0; k < r.angle_err.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%s%.3f/%.3f", k ? " " : "", r.angle_err[k], r.offset_err[k]);
    errors += buf;
  }
  std::printf("%-8s %-22s %7zu  %zu/%zu  %5zu  %5zu  %6.2f  %s\n", set.c_str(), r.name.c_str(), r.points, r.true_found, r.truths,
              r.found, r.false_planes, r.seconds, errors.c_str());
}

}  // namespace

int RunMirrorBench(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, {"set", "poses", "conditions", "threads"}, {"verbose"});
  if (!flags.ok()) {
    std::fprintf(stderr, "symscan-bench mirror: %s\n", flags.status().ToString().c_str());
    return 2;
  }
  const std::string set = flags->Get("set").value_or("all");
  if (set != "all" && set != "tuning" && set != "heldout") {
    std::fprintf(stderr, "symscan-bench mirror: --set takes all, tuning or heldout, not '%s'\n", set.c_str());
    return 2;
  }
  FeaturesOptions fo;
  if (auto t = flags->GetInt("threads", 0, 1024); t.ok() && *t) fo.threads = static_cast<int>(**t);
  std::vector<std::string> conditions = {"clean", "noisy"};
  if (auto c = flags->Get("conditions")) conditions = *c == "clean" ? std::vector<std::string>{"clean"}
                                                       : *c == "noisy" ? std::vector<std::string>{"noisy"} : conditions;
  struct Set {
    std::string name;
    std::vector<std::string> objects;
    std::vector<std::uint64_t> poses;
  };
  std::vector<Set> sets;
  if (set != "heldout") sets.push_back({"tuning", {"chair", "table", "mug"}, {1, 2}});
  if (set != "tuning") sets.push_back({"heldout", {"stool", "vase", "bracket"}, {101, 102}});
  if (auto p = flags->Get("poses"))
    for (Set& s : sets) s.poses = Numbers(*p);
  std::printf("%-8s %-22s %7s  %s  %5s  %5s  %6s  %s\n", "set", "object", "points", "true", "found", "false", "sec",
              "per true plane: angle deg / offset % of diagonal to the nearest found");
  struct Summary {
    std::size_t runs = 0, truths = 0, true_found = 0, false_planes = 0;
    std::vector<double> angles, offsets, seconds;
  };
  std::vector<std::pair<std::string, Summary>> summaries;
  int failures = 0;
  for (const Set& s : sets) {
    for (const std::string& condition : conditions) {
      Summary sum;
      for (const std::string& object : s.objects) {
        for (std::uint64_t pose : s.poses) {
          const eval::SingleObject obj = eval::BuildSingleObject({.object = object, .pose_seed = pose, .noisy = condition == "noisy"});
          Run run;
          if (!RunObject(obj, fo, flags->Has("verbose"), run)) {
            ++failures;
            continue;
          }
          PrintRun(s.name, run);
          ++sum.runs;
          sum.truths += run.truths;
          sum.true_found += run.true_found;
          sum.false_planes += run.false_planes;
          sum.angles.insert(sum.angles.end(), run.angle_err.begin(), run.angle_err.end());
          sum.offsets.insert(sum.offsets.end(), run.offset_err.begin(), run.offset_err.end());
          sum.seconds.push_back(run.seconds);
        }
      }
      summaries.push_back({s.name + " " + condition, std::move(sum)});
    }
  }
  const auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::printf("== per set: true planes found (within %.1f deg and %.1f %% of the diagonal), false planes, median errors\n",
              kMaxAngleDeg, 100 * kMaxOffsetDiag);
  for (const auto& [name, sum] : summaries) {
    std::printf("  %-16s runs %2zu  found %2zu/%2zu  false %2zu  median angle %.3f deg  median offset %.3f %%  max angle %.3f  median %.2f s\n",
                name.c_str(), sum.runs, sum.true_found, sum.truths, sum.false_planes, median(sum.angles), median(sum.offsets),
                sum.angles.empty() ? 0.0 : *std::max_element(sum.angles.begin(), sum.angles.end()), median(sum.seconds));
  }
  for (const std::string& file : flags->positional()) {
    auto scan = ReadScan(file);
    if (!scan.ok()) {
      std::fprintf(stderr, "%s: %s\n", file.c_str(), scan.status().ToString().c_str());
      ++failures;
      continue;
    }
    FeaturesResult features;
    const auto t0 = std::chrono::steady_clock::now();
    auto r = Reflections(std::move(*scan), fo, features);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!r.ok()) {
      std::fprintf(stderr, "%s: %s\n", file.c_str(), r.status().ToString().c_str());
      ++failures;
      continue;
    }
    std::printf("%s: %zu points, %zu planes (%.2f s)\n", file.c_str(), features.cloud.size(), r->planes.size(), seconds);
    for (const GlobalReflection& g : r->planes) {
      std::printf("  normal (%.4f %.4f %.4f) offset %.4f  support %.3f  rms %.4g  slide %.3g  pin %.3g%s\n", g.normal.x(),
                  g.normal.y(), g.normal.z(), g.offset + g.normal.dot(features.cloud.origin), g.support, g.rms, g.slide, g.pin,
                  g.axial ? "  axial family" : "");
    }
  }
  return failures == 0 ? 0 : 1;
}

}  // namespace symscan::bench
