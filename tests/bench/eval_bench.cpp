// symscan-bench eval: detection with default options on scenes built by tests/eval (scene
// families the detector's own tests never use), scored by strict recall and geometric precision
// (tests/eval/detection_metrics.h). Scenes come in two fixed sets: the tuning set (scene seeds
// 1-2) and the held-out set (scene seeds 101-102) that no default is chosen on. Each scene runs
// clean and noisy (range noise 0.5 x spacing, missing-data holes), each with detection seeds
// 1..3. Prints one line per run, then per-family and per-set means side by side.
// The real set (--set real) runs third-party models with exactly repeated parts, converted to
// OBJ by ./dev.sh data into DATA/real/, with ground truth from the mesh itself
// (tests/eval/mesh_copies.h): each model once as a simulated scan from stations around it and
// once as the mesh, the way `symscan detect model.obj` samples it.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "tests/bench/flags.h"
#include "engine/io/ply_writer.h"
#include "engine/io/read_scan.h"
#include "engine/pipeline/detect_pipeline.h"
#include "engine/pipeline/peak_memory.h"
#include "engine/preprocess/sample_mesh.h"
#include "engine/spatial/kd_tree.h"
#include "tests/eval/detection_metrics.h"
#include "tests/eval/mesh_copies.h"
#include "tests/eval/scene_families.h"
#include "tests/eval/triangle_bvh.h"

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

// The detection's labels per point of a scan of `n` points; processed point k is scan point
// `index[k]`. Transforms move from the processed cloud's frame to the scan's (`shift` = processed
// origin - scan origin).
eval::DetectionLabels LabelsOf(const DetectResult& r, std::size_t n, const std::vector<std::uint32_t>& index,
                               const Eigen::Vector3d& shift) {
  eval::DetectionLabels labels;
  labels.point_symmetry.assign(n, -1);
  labels.point_instance.assign(n, -1);
  for (std::size_t k = 0; k < r.features.cloud.size(); ++k) {
    const std::uint32_t i = index[k];
    labels.point_symmetry[i] = r.detection.point_symmetry[k];
    labels.point_instance[i] = r.detection.point_instance[k];
  }
  for (const auto& sym : r.detection.symmetries) {
    std::vector<RigidTransform> ts;
    for (const auto& t : sym.instances) {
      ts.push_back(RigidTransform::Translation(shift) * t * RigidTransform::Translation(-shift));
    }
    labels.transforms.push_back(std::move(ts));
  }
  return labels;
}

// With `write_dir`: the scan with its truth (element, type) and the detection's labels
// (symmetry, instance) as int properties, to render or open in a viewer.
void WriteLabelled(const std::string& write_dir, const std::string& name, std::uint64_t seed,
                   const eval::LabelledMesh& mesh, const eval::SimulatedScan& scan,
                   const eval::DetectionLabels& labels) {
  if (write_dir.empty()) return;
  std::string file = name + "-d" + std::to_string(seed) + ".ply";
  std::replace(file.begin(), file.end(), '/', '-');
  std::replace(file.begin(), file.end(), ' ', '_');
  const std::size_t n = scan.cloud.size();
  std::vector<std::int32_t> type(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (scan.element[i] >= 0) type[i] = mesh.elements[static_cast<std::size_t>(scan.element[i])].type;
  }
  const auto ints = [](const std::vector<int>& v) { return std::vector<std::int32_t>(v.begin(), v.end()); };
  if (Status st = WritePly((std::filesystem::path(write_dir) / file).string(), scan.cloud,
                           {{"element", ints(scan.element)}, {"type", type}, {"symmetry", ints(labels.point_symmetry)},
                            {"instance", ints(labels.point_instance)}});
      !st.ok()) {
    std::fprintf(stderr, "%s\n", st.ToString().c_str());
  }
}

// Scores a detection (`r` null: the run found nothing); with `verbose`, prints every symmetry.
bool ScoreRun(const std::string& name, const eval::LabelledMesh& mesh, const eval::SimulatedScan& scan,
              const eval::DetectionLabels& labels, const DetectResult* r, double tolerance, bool verbose,
              eval::DetectionScore& score) {
  auto s = eval::ScoreDetection(mesh, scan, labels, {.tolerance = tolerance});
  if (!s.ok()) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), s.status().ToString().c_str());
    return false;
  }
  score = *s;
  if (r == nullptr) return true;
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

// RunDetect, stopped after `time_limit` seconds (0 = no limit); a stopped run returns
// CANCELLED with `timed_out` set.
StatusOr<DetectResult> DetectWithin(ScanData input, const DetectOptions& options, double time_limit, bool& timed_out) {
  Progress progress;
  std::mutex mu;
  std::condition_variable cv;
  bool done = false;  // guarded by mu
  std::thread watchdog;
  if (time_limit > 0) {
    watchdog = std::thread([&] {
      std::unique_lock lock(mu);
      if (!cv.wait_for(lock, std::chrono::duration<double>(time_limit), [&] { return done; })) progress.RequestStop();
    });
  }
  auto r = RunDetect(std::move(input), options, progress);
  {
    std::lock_guard lock(mu);
    done = true;
  }
  cv.notify_all();
  if (watchdog.joinable()) watchdog.join();
  timed_out = !r.ok() && progress.stop_requested();
  return r;
}

struct RunOutcome {
  eval::DetectionScore score;
  double seconds = 0;
  bool timed_out = false;  // stopped at the time limit: scored as finding nothing
};

// Runs the detection on `input`, then scores it against `scan`, whose point i is input point
// i; processed point k is input point index[k].
bool DetectAndScore(const std::string& name, ScanData input, const eval::LabelledMesh& mesh,
                    const eval::SimulatedScan& scan, double tolerance, std::uint64_t seed, const DetectOptions& base,
                    double time_limit, const std::string& write_dir, bool verbose, std::chrono::steady_clock::time_point t0,
                    RunOutcome& out) {
  DetectOptions o = base;
  o.features.seed = o.symmetry.seed = seed;
  auto r = DetectWithin(std::move(input), o, time_limit, out.timed_out);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  eval::DetectionLabels labels;
  if (r.ok()) {
    if (r->features.input_index.size() != scan.cloud.size()) {
      std::fprintf(stderr, "%s: the pipeline processed %zu points, the scored scan has %zu\n", name.c_str(),
                   r->features.input_index.size(), scan.cloud.size());
      return false;
    }
    // The scan and the processed cloud share the input's origin but for a shift.
    const Eigen::Vector3d shift = r->features.cloud.origin - scan.cloud.origin;
    // Labels are carried over by index, so the pipeline's points must be the scored ones (a
    // mesh's samples included); only --mls moves them.
    if (!o.features.mls_projection) {
      for (std::size_t k = 0; k < r->features.cloud.size(); ++k) {
        const Eigen::Vector3d d = r->features.cloud.positions[k].cast<double>() + shift -
                                  scan.cloud.positions[r->features.input_index[k]].cast<double>();
        if (d.norm() > 1e-3 * tolerance) {
          std::fprintf(stderr, "%s: processed point %zu is not scan point %u\n", name.c_str(), k, r->features.input_index[k]);
          return false;
        }
      }
    }
    labels = LabelsOf(*r, scan.cloud.size(), r->features.input_index, shift);
  } else if (out.timed_out) {
    labels.point_symmetry.assign(scan.cloud.size(), -1);
    labels.point_instance.assign(scan.cloud.size(), -1);
  } else {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), r.status().ToString().c_str());
    return false;
  }
  WriteLabelled(write_dir, name, seed, mesh, scan, labels);
  return ScoreRun(name, mesh, scan, labels, r.ok() ? &*r : nullptr, tolerance, verbose, out.score);
}

// One scene, one detection seed, as a user runs it: the scan goes through a PLY file.
bool RunOne(const std::string& name, const eval::LabelledMesh& mesh, const eval::SimulatedScan& scan, double tolerance,
            std::uint64_t seed, const DetectOptions& base, double time_limit, const std::string& write_dir, bool verbose,
            RunOutcome& out) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("symscan-eval-" + std::to_string(::getpid()) + ".ply")).string();
  if (Status st = WritePly(path, scan.cloud); !st.ok()) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), st.ToString().c_str());
    return false;
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto in = ReadScan(path);
  std::error_code ec;
  std::filesystem::remove(path, ec);
  if (!in.ok()) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), in.status().ToString().c_str());
    return false;
  }
  return DetectAndScore(name, std::move(in).value(), mesh, scan, tolerance, seed, base, time_limit, write_dir, verbose, t0,
                        out);
}

// One mesh, one detection seed, as `symscan detect model.obj` runs it: the pipeline samples
// the mesh (SampleMesh, seeded with the detection seed) and detects on the samples. The same
// sampling, done here, is the scored "scan": each sample takes the element of the face it
// lies on and is its own true position.
bool RunMeshOne(const std::string& name, const std::string& path, const eval::LabelledMesh& mesh, std::uint64_t seed,
                const DetectOptions& base, double time_limit, const std::string& write_dir, bool verbose,
                std::size_t& points, RunOutcome& out) {
  const auto t0 = std::chrono::steady_clock::now();
  auto in = ReadScan(path);
  if (!in.ok() || !in->mesh) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), in.ok() ? "no mesh" : in.status().ToString().c_str());
    return false;
  }
  MeshSamplingOptions sampling = base.features.mesh_sampling;
  sampling.seed = seed;  // as RunFeatures seeds it
  auto samples = SampleMesh(*in->mesh, sampling);
  if (!samples.ok()) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), samples.status().ToString().c_str());
    return false;
  }
  eval::SimulatedScan scan;
  scan.cloud.origin = samples->cloud.origin;
  scan.cloud.positions = std::move(samples->cloud.positions);
  scan.true_position = scan.cloud.positions;
  const std::size_t n = scan.cloud.size();
  scan.element.assign(n, -1);
  scan.station.assign(n, 0);
  const eval::TriangleBvh bvh(mesh.mesh);
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
  for (const auto& v : mesh.mesh.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  const double reach = 1e-5 * static_cast<double>((hi - lo).norm());  // float rounding of a sample on its face
  const Eigen::Vector3d to_mesh = scan.cloud.origin - mesh.mesh.origin;
  for (std::size_t k = 0; k < n; ++k) {
    const auto hit = bvh.Closest(scan.cloud.positions[k].cast<double>() + to_mesh, reach);
    if (!hit) {
      std::fprintf(stderr, "%s: sample %zu lies on no face\n", name.c_str(), k);
      return false;
    }
    scan.element[k] = mesh.face_element[hit->face];
  }
  points = n;
  const double tolerance = 2.5 * MedianSpacing(scan.cloud.positions);
  return DetectAndScore(name, std::move(in).value(), mesh, scan, tolerance, seed, base, time_limit, write_dir, verbose, t0,
                        out);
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

// The real set: DATA/real/<name>.obj, converted by ./dev.sh data from Debian's
// assimp-testmodels (docs/evaluation.md lists sources and licences).
struct RealModel {
  const char* name;
  int up_axis;  // 1 = y, 2 = z: the scanner stations stand around this axis
};

const std::vector<RealModel>& RealModels() {
  static const std::vector<RealModel> models = {
      {"fzk-haus", 1},   {"regr01-house", 2}, {"2cylinder-engine", 1}, {"milk-truck", 1}, {"jeep", 1},
      {"at-at", 2},      {"spider", 1},       {"teapots", 1},          {"mannequin", 1}, {"phosphoric-acid", 1},
  };
  return models;
}

// Three stations on a ring around the model's up axis, a model diagonal from its centre and
// 0.4 diagonals above it, with the angular step that gives a ray spacing of `spacing` at the
// model's centre.
eval::ScannerOptions RealScanner(const eval::LabelledMesh& mesh, int up_axis, double spacing) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& v : mesh.mesh.vertices) {
    lo = lo.cwiseMin(v.cast<double>());
    hi = hi.cwiseMax(v.cast<double>());
  }
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const double diagonal = (hi - lo).norm();
  const int a = (up_axis + 1) % 3, b = (up_axis + 2) % 3;
  eval::ScannerOptions o;
  for (int k = 0; k < 3; ++k) {
    const double az = 2 * std::numbers::pi * (k + 0.1) / 3;
    Eigen::Vector3d s = centre;
    s[a] += diagonal * std::cos(az);
    s[b] += diagonal * std::sin(az);
    s[up_axis] += 0.4 * diagonal;
    o.stations.push_back(s);
  }
  o.angular_step = spacing / (1.08 * diagonal);
  o.seed = 1;
  return o;
}

constexpr double kRealScanPoints = 200000;

struct RealRow {
  std::string model, condition;
  eval::DetectionScore score;
  double seconds = 0;
  std::size_t points = 0;
  bool timed_out = false;
};

// Runs every model found in `data_dir` in the conditions asked for; missing models are
// reported and skipped.
bool RunRealSet(const std::string& data_dir, const std::vector<std::string>& names,
                const std::vector<std::string>& conditions, const std::vector<std::uint64_t>& seeds,
                const DetectOptions& base, double time_limit, const std::string& write_dir, bool verbose,
                std::vector<RealRow>& rows) {
  for (const std::string& name : names) {
    const auto it = std::find_if(RealModels().begin(), RealModels().end(), [&](const RealModel& m) { return m.name == name; });
    const std::string path = (std::filesystem::path(data_dir) / "real" / (name + ".obj")).string();
    if (!std::filesystem::exists(path)) {
      std::printf("real %-29s skipped: %s is missing (./dev.sh data)\n", name.c_str(), path.c_str());
      continue;
    }
    auto in = ReadScan(path);
    if (!in.ok() || !in->mesh) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), in.ok() ? "no mesh" : in.status().ToString().c_str());
      return false;
    }
    auto copies = eval::FindMeshCopies(*in->mesh);
    if (!copies.ok()) {
      std::fprintf(stderr, "%s: %s\n", name.c_str(), copies.status().ToString().c_str());
      return false;
    }
    const eval::LabelledMesh& mesh = copies->labelled;
    std::vector<std::size_t> per_type(mesh.type_names.size(), 0);
    for (const auto& e : mesh.elements) ++per_type[static_cast<std::size_t>(e.type)];
    std::size_t element_faces = 0;
    for (const int e : mesh.face_element) element_faces += e >= 0 ? 1 : 0;
    std::string largest;
    std::vector<std::size_t> order(per_type.size());
    for (std::size_t t = 0; t < order.size(); ++t) order[t] = t;
    std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
      return per_type[x] * copies->type_faces[x] > per_type[y] * copies->type_faces[y];
    });
    for (std::size_t k = 0; k < std::min<std::size_t>(4, order.size()); ++k) {
      largest += " " + std::to_string(per_type[order[k]]) + "x" + std::to_string(copies->type_faces[order[k]]);
    }
    std::printf("real %-29s %zu triangles, %zu components, %zu types, %zu copies on %.0f%% of the triangles (largest types, "
                "copies x triangles:%s)\n", name.c_str(), mesh.mesh.faces.size(), copies->components, mesh.type_names.size(),
                mesh.elements.size(), 100.0 * static_cast<double>(element_faces) / static_cast<double>(mesh.mesh.faces.size()),
                largest.c_str());
    std::fflush(stdout);
    for (const std::string& condition : conditions) {
      eval::SimulatedScan scan;
      double tolerance = 0;
      if (condition == "scan") {
        // How much of a model the stations see varies (an engine hides most of its surface), so
        // the ray spacing is set from a first, coarse scan to give about kRealScanPoints returns.
        double area = 0;
        for (std::size_t f = 0; f < mesh.mesh.faces.size(); ++f) area += 0.5 * static_cast<double>(mesh.mesh.FaceNormalScaled(f).norm());
        double spacing = 2 * std::sqrt(area / kRealScanPoints);
        const std::size_t coarse = eval::SimulateScan(mesh, RealScanner(mesh, it->up_axis, spacing)).cloud.size();
        spacing *= std::sqrt(static_cast<double>(std::max<std::size_t>(coarse, 1)) / kRealScanPoints);
        scan = eval::SimulateScan(mesh, RealScanner(mesh, it->up_axis, spacing));
        tolerance = 2.5 * MedianSpacing(scan.cloud.positions);
      }
      for (const std::uint64_t seed : seeds) {
        RealRow row{name, condition, {}, 0, 0, false};
        const std::string label = "real " + name + "/" + condition;
        RunOutcome out;
        if (condition == "scan") {
          row.points = scan.cloud.size();
          if (!RunOne(label, mesh, scan, tolerance, seed, base, time_limit, write_dir, verbose, out)) return false;
        } else if (!RunMeshOne(label, path, mesh, seed, base, time_limit, write_dir, verbose, row.points, out)) {
          return false;
        }
        row.score = out.score, row.seconds = out.seconds, row.timed_out = out.timed_out;
        std::printf("%-34s %8zu %5llu %7.3f %7.3f %9.3f %6zu %5zu %10.3f %7.1f%s\n", label.c_str(), row.points,
                    static_cast<unsigned long long>(seed), row.score.recall_strict, row.score.recall_loose,
                    row.score.precision, row.score.pairs, row.score.symmetries, row.score.background_labelled, row.seconds,
                    row.timed_out ? "  stopped at the time limit" : "");
        std::fflush(stdout);
        rows.push_back(row);
      }
    }
  }
  return true;
}

// One line per model and condition (means over detection seeds), then one per condition.
void PrintRealTable(const std::vector<RealRow>& rows) {
  struct Acc {
    double points = 0, eligible = 0, recall = 0, loose = 0, pair_weight = 0, correct_weight = 0, background = 0,
           symmetries = 0, seconds = 0;
    std::size_t runs = 0, stopped = 0;
    void Add(const RealRow& r) {
      points += static_cast<double>(r.points);
      eligible += static_cast<double>(r.score.eligible_elements);
      recall += r.score.recall_strict;
      loose += r.score.recall_loose;
      pair_weight += r.score.pair_weight;
      correct_weight += r.score.correct_pair_weight;
      background += r.score.background_labelled;
      symmetries += static_cast<double>(r.score.symmetries);
      seconds += r.seconds;
      stopped += r.timed_out ? 1 : 0;
      ++runs;
    }
    void Print(const std::string& model, const std::string& condition) const {
      const double k = runs ? 1.0 / static_cast<double>(runs) : 0;
      const std::string precision = pair_weight > 0 ? std::to_string(correct_weight / pair_weight).substr(0, 5) : "-";
      std::printf("  %-18s %-9s %4zu %8.0f %8.1f %7.3f %7.3f %9s %10.3f %5.1f %7.1f %7zu\n", model.c_str(), condition.c_str(),
                  runs, points * k, eligible * k, recall * k, loose * k, precision.c_str(), background * k, symmetries * k,
                  seconds * k, stopped);
    }
  };
  std::printf("\n== real models (means over detection seeds; stopped: runs stopped at --time-limit, scored as finding "
              "nothing)\n  %-18s %-9s %4s %8s %8s %7s %7s %9s %10s %5s %7s %7s\n", "model", "condition", "runs", "points",
              "eligible", "recall", "loose", "precision", "background", "syms", "seconds", "stopped");
  std::vector<std::pair<std::string, std::string>> keys;
  std::map<std::pair<std::string, std::string>, Acc> by_model, by_condition;
  for (const auto& r : rows) {
    const std::pair<std::string, std::string> key{r.model, r.condition};
    if (!by_model.count(key)) keys.push_back(key);
    by_model[key].Add(r);
    by_condition[{"mean", r.condition}].Add(r);
  }
  for (const auto& k : keys) by_model[k].Print(k.first, k.second);
  for (const auto& [k, acc] : by_condition) acc.Print(k.first, k.second);
}

void PrintHeader(const char* title) {
  std::printf("\n== %s\n  %-34s %4s  %7s  %7s  %9s  %10s  %6s  %8s\n", title, "", "runs", "recall", "loose", "precision",
              "background", "mixed", "seconds");
}

}  // namespace

int RunEvalBench(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, {"set", "families", "seeds", "scene-seeds", "conditions", "threads", "write", "data", "models", "time-limit",
                                                  "corner-window-scale", "smoothing-max-angle", "min-feature-voxels",
                                                  "min-feature-support", "score-exponent", "trace-rounds", "max-flat-steps", "oriented-planes", "voxel-size-res", "comparison-radius-cells", "epsilon-feat-factor", "mesh-lines", "border-lines", "border-gap", "border-beyond", "segments", "segment-complete", "verify", "max-support-share", "support-area", "size-ratio", "min-cover", "min-best-cover", "segment-tolerance", "segment-tolerance-noise", "support-reach", "strict-cover", "mesh-parts", "split-concave", "concave-bend", "min-group-points", "min-segment-points", "snap"}, {"verbose"});
  if (!flags.ok()) {
    std::fprintf(stderr, "symscan-bench eval: %s\n", flags.status().ToString().c_str());
    return 2;
  }
  const std::string set = flags->Get("set").value_or("all");
  if (set != "all" && set != "tuning" && set != "heldout" && set != "real") {
    std::fprintf(stderr, "symscan-bench eval: --set takes all, tuning, heldout or real, not '%s'\n", set.c_str());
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
  // Real models run detection seed 1 unless --seeds says otherwise: a mesh run can take the
  // whole time limit, and ten models at three seeds would take half an hour.
  std::vector<std::uint64_t> seeds = {1, 2, 3}, real_seeds = {1};
  if (auto s = flags->Get("seeds")) seeds = real_seeds = ParseList(*s);
  // Synthetic scenes run clean and noisy, real models as a scan and as the mesh.
  std::vector<std::string> conditions = {"clean", "noisy"}, real_conditions = {"scan", "mesh"};
  if (auto c = flags->Get("conditions")) {
    conditions.clear(), real_conditions.clear();
    for (const std::string& name : ParseNames(*c)) {
      if (name == "clean" || name == "noisy") {
        conditions.push_back(name);
      } else if (name == "scan" || name == "mesh") {
        real_conditions.push_back(name);
      } else {
        std::fprintf(stderr, "symscan-bench eval: unknown condition '%s' (clean, noisy, scan, mesh)\n", name.c_str());
        return 2;
      }
    }
  }
  std::vector<std::string> models;
  for (const auto& m : RealModels()) models.push_back(m.name);
  if (auto m = flags->Get("models")) models = ParseNames(*m);
  for (const auto& m : models) {
    if (std::none_of(RealModels().begin(), RealModels().end(), [&](const RealModel& r) { return r.name == m; })) {
      std::fprintf(stderr, "symscan-bench eval: unknown model '%s'\n", m.c_str());
      return 2;
    }
  }
  std::string data_dir = "build/data";
  if (const char* env = std::getenv("SYMSCAN_TEST_DATA"); env && *env) data_dir = env;
  if (auto d = flags->Get("data")) data_dir = *d;
  // Real models only: a run still going after this many seconds is stopped and scored as
  // finding nothing (0 = no limit).
  double time_limit = 45;
  if (auto v = flags->GetDouble("time-limit"); v.ok() && *v) time_limit = **v;
  DetectOptions base;
  // Ablations: one option changed from its default for every run.
  if (auto v = flags->GetDouble("corner-window-scale"); v.ok() && *v) base.features.lines.corner_window_scale = **v;
  if (auto v = flags->GetDouble("smoothing-max-angle"); v.ok() && *v) base.features.normal_smoothing_max_angle = **v;
  if (auto v = flags->GetInt("min-feature-voxels", 0, 1 << 30); v.ok() && *v) base.symmetry.validation.min_feature_voxels = static_cast<std::size_t>(**v);
  if (auto v = flags->GetDouble("min-feature-support"); v.ok() && *v) base.symmetry.validation.min_feature_support = **v;
  if (auto v = flags->GetDouble("score-exponent"); v.ok() && *v) base.symmetry.validation.score_exponent = **v;
  if (auto v = flags->GetInt("trace-rounds", 0, 100); v.ok() && *v) base.features.lines.trace_rounds = static_cast<int>(**v);
  if (auto v = flags->GetInt("max-flat-steps", -1, 1000); v.ok() && *v) base.symmetry.validation.max_flat_steps = static_cast<int>(**v);
  if (auto v = flags->GetInt("oriented-planes", 0, 1); v.ok() && *v) base.symmetry.validation.oriented_planes = **v != 0;
  if (auto v = flags->GetDouble("epsilon-feat-factor"); v.ok() && *v) base.features.epsilon_feat_factor = **v;
  if (auto v = flags->GetInt("border-lines", 0, 1); v.ok() && *v) base.features.border_lines = **v != 0;
  if (auto v = flags->GetDouble("border-gap"); v.ok() && *v) base.features.border.min_gap_deg = **v;
  if (auto v = flags->GetInt("segments", 0, 1); v.ok() && *v) base.symmetry.segments.enabled = **v != 0;
  if (auto v = flags->GetInt("segment-complete", 0, 1); v.ok() && *v) base.symmetry.segments.complete = **v != 0;
  if (auto v = flags->GetInt("min-group-points", 1, 100000000); v.ok() && *v) base.symmetry.segments.min_group_points = static_cast<std::size_t>(**v);
  if (auto v = flags->GetInt("min-segment-points", 10, 100000000); v.ok() && *v) base.symmetry.segments.min_segment_points = static_cast<std::size_t>(**v);
  if (auto v = flags->GetInt("mesh-parts", 0, 1); v.ok() && *v) base.symmetry.segments.split_mesh_parts = **v != 0;
  if (auto v = flags->GetInt("split-concave", 0, 1); v.ok() && *v) base.symmetry.segments.split_concave = **v != 0;
  if (auto v = flags->GetDouble("concave-bend"); v.ok() && *v) base.symmetry.segments.concave.min_bend_deg = **v;
  if (auto v = flags->GetInt("snap", 0, 1); v.ok() && *v) base.reflection_snap.enabled = **v != 0;
  if (auto v = flags->GetInt("verify", 0, 1); v.ok() && *v) base.symmetry.verification.enabled = **v != 0;
  if (auto v = flags->GetDouble("max-support-share"); v.ok() && *v) base.symmetry.verification.max_support_share = **v;
  if (auto v = flags->GetDouble("support-area"); v.ok() && *v) base.symmetry.segments.support.min_area_fraction = **v;
  if (auto v = flags->GetInt("support-reach", 1, 3); v.ok() && *v) base.symmetry.segments.support.reach_cells = static_cast<int>(**v);
  if (auto v = flags->GetDouble("size-ratio"); v.ok() && *v) base.symmetry.segments.max_size_ratio = **v;
  if (auto v = flags->GetDouble("min-cover"); v.ok() && *v) base.symmetry.segments.min_cover = **v;
  if (auto v = flags->GetDouble("strict-cover"); v.ok() && *v) base.symmetry.segments.strict_cover = **v;
  if (auto v = flags->GetDouble("segment-tolerance"); v.ok() && *v) base.symmetry.segments.tolerance_res = **v;
  if (auto v = flags->GetDouble("segment-tolerance-noise"); v.ok() && *v) base.symmetry.segments.tolerance_noise = **v;
  if (auto v = flags->GetDouble("min-best-cover"); v.ok() && *v) base.symmetry.segments.min_best_cover = **v;
  if (auto v = flags->GetInt("border-beyond", 0, 1000); v.ok() && *v) base.features.border.min_beyond_points = static_cast<std::size_t>(**v);
  if (auto v = flags->Get("mesh-lines")) {
    if (*v != "exact" && *v != "mls") {
      std::fprintf(stderr, "symscan-bench eval: --mesh-lines takes exact or mls, not '%s'\n", v->c_str());
      return 2;
    }
    base.features.mesh_lines = *v == "mls" ? MeshLinesMode::kMls : MeshLinesMode::kExact;
  }
  if (auto v = flags->GetDouble("voxel-size-res"); v.ok() && *v) base.symmetry.validation.voxel_size_res = **v;
  if (auto v = flags->GetDouble("comparison-radius-cells"); v.ok() && *v) base.symmetry.validation.comparison_radius_cells = **v;
  if (Status st = base.Validate(); !st.ok()) {
    std::fprintf(stderr, "symscan-bench eval: %s\n", st.ToString().c_str());
    return 2;
  }
  const std::string write_dir = flags->Get("write").value_or("");
  const bool verbose = flags->Has("verbose");
  if (!write_dir.empty()) std::filesystem::create_directories(write_dir);
  if (auto t = flags->GetInt("threads", 0, 1024); t.ok() && *t) base.features.threads = static_cast<int>(**t);

  std::vector<std::pair<std::string, std::vector<std::uint64_t>>> sets;
  if (set == "all" || set == "tuning") sets.push_back({"tuning", {1, 2}});
  if (set == "all" || set == "heldout") sets.push_back({"heldout", {101, 102}});
  if (auto ss = flags->Get("scene-seeds"); ss && set != "real") sets = {{"custom", ParseList(*ss)}};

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
            RunOutcome out;
            if (!RunOne(scene.name, scene.mesh, scan, tolerance, seed, base, 0, write_dir, verbose, out)) return 1;
            row.score = out.score, row.seconds = out.seconds;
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
  std::vector<RealRow> real_rows;
  if ((set == "all" || set == "real") &&
      !RunRealSet(data_dir, models, real_conditions, real_seeds, base, time_limit, write_dir, verbose, real_rows)) {
    return 1;
  }
  if (!rows.empty()) {
    PrintHeader("per family and condition (means over scene and detection seeds)");
    std::map<std::string, Mean> by_family;
    for (const auto& r : rows) by_family[r.set + " " + r.family + " " + r.condition].Add(r);
    for (const auto& [k, m] : by_family) m.Print(k);
    PrintHeader("per set (means over every run)");
    std::map<std::string, Mean> by_set;
    for (const auto& r : rows) by_set[r.set + " " + r.condition].Add(r);
    for (const auto& [k, m] : by_set) m.Print(k);
  }
  if (!real_rows.empty()) PrintRealTable(real_rows);
  std::printf("\npeak RSS %.0f MiB. recall: strict (one instance covers half of an element, another instance half of "
              "another copy); loose: one symmetry does; precision: geometric (T_j T_i^-1 carries instance i onto the "
              "surface), pooled over the runs' instance pairs; background: share of plate/wall/floor points labelled; mixed: symmetries per run whose "
              "instances sit on different element types.\n",
              PeakMemoryMb());
  return 0;
}

}  // namespace symscan::bench
