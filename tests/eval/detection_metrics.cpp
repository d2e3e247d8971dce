#include "tests/eval/detection_metrics.h"

#include <algorithm>
#include <map>
#include <set>
#include <string>

#include <tbb/parallel_for.h>

#include "tests/eval/triangle_bvh.h"

namespace symscan::eval {
namespace {

using Key = std::pair<int, int>;  // (symmetry, instance)

struct Coverage {
  std::vector<std::size_t> element_points;           // per element
  std::map<Key, std::map<int, std::size_t>> counts;  // (s, i) -> element -> points
  std::map<int, std::map<int, std::size_t>> by_symmetry;  // s -> element -> points
  std::map<Key, std::vector<std::uint32_t>> members;      // (s, i) -> scan points

  double Of(int s, int i, int e) const {
    const auto it = counts.find({s, i});
    if (it == counts.end()) return 0;
    const auto jt = it->second.find(e);
    return jt == it->second.end() ? 0.0 : static_cast<double>(jt->second) / static_cast<double>(element_points[static_cast<std::size_t>(e)]);
  }
  // The share of instance (s, i)'s points that lie on element e.
  double ShareOfInstance(int s, int i, int e) const {
    const auto it = counts.find({s, i});
    const auto mt = members.find({s, i});
    if (it == counts.end() || mt == members.end() || mt->second.empty()) return 0;
    const auto jt = it->second.find(e);
    return jt == it->second.end() ? 0.0 : static_cast<double>(jt->second) / static_cast<double>(mt->second.size());
  }
  // Instance (s, i) covers element e: it labels `cover` of e, or e holds `cover` of the
  // instance (a piece of a large element, such as a quarter of a surface of revolution).
  bool Covers(int s, int i, int e, double cover) const { return Of(s, i, e) >= cover || ShareOfInstance(s, i, e) >= cover; }
};

Coverage Count(const LabelledMesh& mesh, const SimulatedScan& scan, const DetectionLabels& labels) {
  Coverage c;
  c.element_points.assign(mesh.elements.size(), 0);
  for (std::size_t p = 0; p < scan.element.size(); ++p) {
    const int e = scan.element[p], s = labels.point_symmetry[p], i = labels.point_instance[p];
    if (e >= 0) ++c.element_points[static_cast<std::size_t>(e)];
    if (s < 0 || i < 0) continue;
    c.members[{s, i}].push_back(static_cast<std::uint32_t>(p));
    if (e >= 0) {
      ++c.counts[{s, i}][e];
      ++c.by_symmetry[s][e];
    }
  }
  return c;
}

void ScoreRecall(const LabelledMesh& mesh, const Coverage& c, const ScoreOptions& o, DetectionScore& out) {
  // Eligible elements: seen well enough, of a type with another such copy.
  std::map<int, std::size_t> seen_per_type;
  for (std::size_t e = 0; e < mesh.elements.size(); ++e) {
    if (c.element_points[e] >= o.min_element_points) ++seen_per_type[mesh.elements[e].type];
  }
  const auto eligible = [&](int e) {
    return c.element_points[static_cast<std::size_t>(e)] >= o.min_element_points &&
           seen_per_type[mesh.elements[static_cast<std::size_t>(e)].type] >= 2;
  };
  // Per symmetry: the (instance, element) pairs where the instance covers the element, and the
  // elements the symmetry as a whole covers.
  std::map<int, std::vector<std::pair<int, int>>> covered;
  for (const auto& [key, hist] : c.counts) {
    for (const auto& [e, count] : hist) {
      if (c.Of(key.first, key.second, e) >= o.cover) covered[key.first].emplace_back(key.second, e);
    }
  }
  std::map<int, std::vector<int>> covered_by_symmetry;
  for (const auto& [s, hist] : c.by_symmetry) {
    for (const auto& [e, count] : hist) {
      if (static_cast<double>(count) >= o.cover * static_cast<double>(c.element_points[static_cast<std::size_t>(e)])) {
        covered_by_symmetry[s].push_back(e);
      }
    }
  }
  std::vector<char> strict(mesh.elements.size(), 0), loose(mesh.elements.size(), 0);
  const auto type_of = [&](int e) { return mesh.elements[static_cast<std::size_t>(e)].type; };
  for (const auto& [s, list] : covered) {
    for (const auto& [a, e] : list) {
      for (const auto& [b, other] : list) {
        if (b != a && other != e && type_of(other) == type_of(e) && eligible(other)) strict[static_cast<std::size_t>(e)] = 1;
      }
    }
  }
  for (const auto& [s, list] : covered_by_symmetry) {
    for (const int e : list) {
      for (const int other : list) {
        if (other != e && type_of(other) == type_of(e) && eligible(other)) loose[static_cast<std::size_t>(e)] = 1;
      }
    }
  }
  for (std::size_t e = 0; e < mesh.elements.size(); ++e) {
    if (!eligible(static_cast<int>(e))) continue;
    ++out.eligible_elements;
    out.found_strict += strict[e];
    out.found_loose += loose[e];
  }
  if (out.eligible_elements > 0) {
    out.recall_strict = static_cast<double>(out.found_strict) / static_cast<double>(out.eligible_elements);
    out.recall_loose = static_cast<double>(out.found_loose) / static_cast<double>(out.eligible_elements);
  }
}

}  // namespace

StatusOr<DetectionScore> ScoreDetection(const LabelledMesh& mesh, const SimulatedScan& scan,
                                        const DetectionLabels& labels, const ScoreOptions& o) {
  const std::size_t n = scan.element.size();
  if (labels.point_symmetry.size() != n || labels.point_instance.size() != n) {
    return InvalidArgumentError("ScoreDetection: " + std::to_string(labels.point_symmetry.size()) + " labels for " +
                                std::to_string(n) + " scan points");
  }
  if (!(o.tolerance > 0)) return InvalidArgumentError("ScoreDetection: tolerance must be > 0");
  for (std::size_t p = 0; p < n; ++p) {
    const int s = labels.point_symmetry[p], i = labels.point_instance[p];
    if (s < 0) continue;
    if (static_cast<std::size_t>(s) >= labels.transforms.size() || i < 0 ||
        static_cast<std::size_t>(i) >= labels.transforms[static_cast<std::size_t>(s)].size()) {
      return InvalidArgumentError("ScoreDetection: point " + std::to_string(p) + " carries symmetry " +
                                  std::to_string(s) + " instance " + std::to_string(i) + ", which has no transform");
    }
  }
  DetectionScore out;
  const Coverage c = Count(mesh, scan, labels);
  ScoreRecall(mesh, c, o, out);

  std::size_t background = 0, background_labelled = 0, labelled = 0;
  for (std::size_t p = 0; p < n; ++p) {
    const bool is_labelled = labels.point_symmetry[p] >= 0;
    labelled += is_labelled ? 1 : 0;
    if (scan.element[p] < 0) {
      ++background;
      background_labelled += is_labelled ? 1 : 0;
    }
  }
  out.background_labelled = background ? static_cast<double>(background_labelled) / static_cast<double>(background) : 0;
  out.labelled_background = labelled ? static_cast<double>(background_labelled) / static_cast<double>(labelled) : 0;

  // Mixed types: the instances' majority element types disagree.
  out.symmetries = labels.transforms.size();
  for (std::size_t s = 0; s < labels.transforms.size(); ++s) {
    out.instances += labels.transforms[s].size();
    std::set<int> types;
    for (std::size_t i = 0; i < labels.transforms[s].size(); ++i) {
      const auto it = c.counts.find({static_cast<int>(s), static_cast<int>(i)});
      if (it == c.counts.end() || it->second.empty()) continue;
      const auto best = std::max_element(it->second.begin(), it->second.end(),
                                         [](const auto& a, const auto& b) { return a.second < b.second; });
      types.insert(mesh.elements[static_cast<std::size_t>(best->first)].type);
    }
    out.mixed_type_symmetries += types.size() > 1 ? 1 : 0;
  }

  // Geometric precision over every ordered pair of non-empty instances.
  struct Pair {
    int s, i, j;
  };
  std::vector<Pair> pairs;
  for (std::size_t s = 0; s < labels.transforms.size(); ++s) {
    for (std::size_t i = 0; i < labels.transforms[s].size(); ++i) {
      if (!c.members.count({static_cast<int>(s), static_cast<int>(i)})) continue;
      for (std::size_t j = 0; j < labels.transforms[s].size(); ++j) {
        if (i != j) pairs.push_back({static_cast<int>(s), static_cast<int>(i), static_cast<int>(j)});
      }
    }
  }
  const TriangleBvh bvh(mesh.mesh);
  std::vector<char> correct(pairs.size(), 0);
  std::vector<double> weight(pairs.size(), 0);
  tbb::parallel_for(std::size_t{0}, pairs.size(), [&](std::size_t k) {
    const Pair& pr = pairs[k];
    const auto& members = c.members.at({pr.s, pr.i});
    const auto& ts = labels.transforms[static_cast<std::size_t>(pr.s)];
    const RigidTransform map = ts[static_cast<std::size_t>(pr.j)] * ts[static_cast<std::size_t>(pr.i)].Inverse();
    const std::size_t step = std::max<std::size_t>(1, members.size() / o.pair_samples);
    std::size_t tried = 0, landed = 0;
    for (std::size_t m = 0; m < members.size(); m += step) {
      const std::uint32_t p = members[m];
      ++tried;
      const Eigen::Vector3d x = map.Apply(scan.cloud.positions[p].cast<double>());
      const auto hit = bvh.Closest(x, o.tolerance);
      if (!hit) continue;
      if (scan.element[p] < 0) {
        ++landed;
        continue;
      }
      const int e = mesh.face_element[hit->face];
      if (e >= 0 && c.Covers(pr.s, pr.j, e, o.landing_cover)) ++landed;
    }
    weight[k] = static_cast<double>(members.size());
    correct[k] = tried > 0 && static_cast<double>(landed) >= o.land_fraction * static_cast<double>(tried);
  });
  double total = 0, good = 0;
  out.symmetry_pairs.assign(labels.transforms.size(), 0);
  out.symmetry_wrong_pairs.assign(labels.transforms.size(), 0);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    total += weight[k];
    good += correct[k] ? weight[k] : 0;
    out.wrong_pairs += correct[k] ? 0 : 1;
    ++out.symmetry_pairs[static_cast<std::size_t>(pairs[k].s)];
    out.symmetry_wrong_pairs[static_cast<std::size_t>(pairs[k].s)] += correct[k] ? 0 : 1;
  }
  out.pair_weight = total;
  out.correct_pair_weight = good;
  out.symmetry_background.assign(labels.transforms.size(), 0);
  {
    std::vector<std::size_t> all(labels.transforms.size(), 0), bg(labels.transforms.size(), 0);
    for (std::size_t p = 0; p < n; ++p) {
      const int s = labels.point_symmetry[p];
      if (s < 0) continue;
      ++all[static_cast<std::size_t>(s)];
      bg[static_cast<std::size_t>(s)] += scan.element[p] < 0 ? 1 : 0;
    }
    for (std::size_t s = 0; s < all.size(); ++s) {
      out.symmetry_background[s] = all[s] ? static_cast<double>(bg[s]) / static_cast<double>(all[s]) : 0;
    }
  }
  out.pairs = pairs.size();
  out.precision = total > 0 ? good / total : 1.0;
  return out;
}

}  // namespace symscan::eval
