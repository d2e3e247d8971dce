#include "engine/pipeline/merge_tile_detections.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <string>

#include <Eigen/Geometry>
#include <spdlog/spdlog.h>

#include "engine/core/union_find.h"
#include "engine/spatial/kd_tree.h"
#include "engine/symmetry/align_on_scan.h"

namespace symscan {

Status TileMergeOptions::Validate() const {
  if (!(duplicate_overlap > 0 && duplicate_overlap <= 1)) return InvalidArgumentError("tile_duplicate_overlap must be in (0, 1]");
  if (!(join_tolerance_res > 0 && std::isfinite(join_tolerance_res))) return InvalidArgumentError("tile_join_tolerance_res must be > 0");
  if (!(min_join_coverage > 0 && min_join_coverage <= 1)) return InvalidArgumentError("tile_min_join_coverage must be in (0, 1]");
  if (join_samples < 10) return InvalidArgumentError("tile_join_samples must be >= 10");
  if (turns < 1 || turns > 4) return InvalidArgumentError("tile_turns must be in [1, 4]");
  if (icp_iterations < 0) return InvalidArgumentError("tile_icp_iterations must be >= 0");
  if (join_instances < 1) return InvalidArgumentError("tile_join_instances must be >= 1");
  if (align_iterations < 0 || align_iterations > 50) return InvalidArgumentError("tile_align_iterations must be in [0, 50]");
  if (align_samples < 12) return InvalidArgumentError("tile_align_samples must be >= 12");
  if (!(max_size_ratio >= 1)) return InvalidArgumentError("tile_max_size_ratio must be >= 1");
  if (!(label_tolerance_feat >= 0) || !std::isfinite(label_tolerance_feat))
    return InvalidArgumentError("tile_label_tolerance_feat must be finite and >= 0");
  return Status::Ok();
}

namespace {

// A tile's symmetry, with what the merge derives from it.
struct Node {
  int tile = 0, symmetry = 0;
  int first_instance = 0;  // its instances' ids in the flat instance list
  int instances = 0;
  std::vector<Eigen::Vector3d> samples;  // urshape points (urshape frame), at most join_samples
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();  // of the urshape's bounding box (x, y, z)
  std::size_t points = 0;                            // urshape points
  std::vector<Eigen::Vector3f> positions;            // urshape points, for the ICP tree
  std::unique_ptr<KdTree> tree;
};

struct Instance {
  int node = 0, index = 0, tile = 0;
  std::vector<std::uint32_t> points;  // whole-scan indices
  bool in_core = false;               // its points' centroid lies in its tile's core
};

struct Edge {
  int to = 0;
  RigidTransform map;  // this node's urshape frame -> `to`'s
};

class Merger {
 public:
  Merger(const PointCloud& whole, const std::vector<TileDetection>& tiles, double eps_res, double eps_feat,
         const TileMergeOptions& o)
      : whole_(whole), tiles_(tiles), eps_feat_(eps_feat), tol_(o.join_tolerance_res * eps_res), o_(o) {}

  StatusOr<TileMergeResult> Run() {
    auto t = std::chrono::steady_clock::now();
    const auto lap = [&t](const char* what) {
      const auto now = std::chrono::steady_clock::now();
      spdlog::debug("merge_tiles: {} {:.3f} s", what, std::chrono::duration<double>(now - t).count());
      t = now;
    };
    SYMSCAN_RETURN_IF_ERROR(Collect());
    lap("collect");
    tree_ = std::make_unique<KdTree>(whole_.positions);
    lap("kd_tree");
    FindDuplicates();
    lap("duplicates");
    JoinByDuplicates();
    lap("join_by_duplicates");
    JoinByShape();
    lap("join_by_shape");
    SettleDuplicates();
    BuildGroups();
    AssignLabels();
    lap("labels");
    return std::move(out_);
  }

 private:
  Status Collect() {
    for (std::size_t t = 0; t < tiles_.size(); ++t) {
      const TileDetection& d = tiles_[t];
      const std::string what = "MergeTileDetections: tile " + std::to_string(t);
      if (d.point_symmetry.size() != d.points.size() || d.point_instance.size() != d.points.size())
        return InvalidArgumentError(what + ": " + std::to_string(d.points.size()) + " points but " +
                                    std::to_string(d.point_symmetry.size()) + " labels");
      std::vector<int> node_of(d.symmetries.size());
      for (std::size_t s = 0; s < d.symmetries.size(); ++s) {
        node_of[s] = static_cast<int>(nodes_.size());
        Node n;
        n.tile = static_cast<int>(t);
        n.symmetry = static_cast<int>(s);
        n.first_instance = static_cast<int>(instances_.size());
        n.instances = static_cast<int>(d.symmetries[s].instances.size());
        for (int i = 0; i < n.instances; ++i) instances_.push_back({static_cast<int>(nodes_.size()), i, static_cast<int>(t), {}, false});
        Describe(d.symmetries[s].urshape, n);
        nodes_.push_back(std::move(n));
      }
      for (std::size_t j = 0; j < d.points.size(); ++j) {
        if (d.points[j] >= whole_.size()) return InvalidArgumentError(what + ": point index " + std::to_string(d.points[j]) + " past the scan");
        const int s = d.point_symmetry[j], i = d.point_instance[j];
        if (s < 0) continue;
        if (s >= static_cast<int>(d.symmetries.size()) || i < 0 || i >= static_cast<int>(d.symmetries[s].instances.size()))
          return InvalidArgumentError(what + ": label (" + std::to_string(s) + ", " + std::to_string(i) + ") names no instance");
        instances_[nodes_[node_of[s]].first_instance + i].points.push_back(d.points[j]);
      }
    }
    for (Instance& in : instances_) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (auto p : in.points) c += whole_.positions[p].cast<double>();
      if (!in.points.empty()) in.in_core = tiles_[in.tile].tile.InCore((c / static_cast<double>(in.points.size())).cast<float>());
    }
    // The trees keep a reference to their points: built once nodes_ no longer moves.
    for (Node& n : nodes_)
      if (!n.positions.empty()) n.tree = std::make_unique<KdTree>(n.positions);
    out_.stats.tile_symmetries = nodes_.size();
    out_.stats.tile_instances = instances_.size();
    return Status::Ok();
  }

  void Describe(const PointCloud& u, Node& n) const {
    n.points = u.size();
    n.positions = u.positions;
    if (u.empty()) return;
    const std::size_t step = std::max<std::size_t>(1, u.size() / static_cast<std::size_t>(o_.join_samples));
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (std::size_t k = 0; k < u.size(); ++k) {
      const Eigen::Vector3d p = u.positions[k].cast<double>();
      n.centroid += p;
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
      if (k % step == 0) n.samples.push_back(p);
    }
    n.centroid /= static_cast<double>(u.size());
    n.extent = hi - lo;
  }

  // Pairs of instances (of different tiles) sharing enough points: candidate maps for joins,
  // and duplicates once their symmetries joined.
  void FindDuplicates() {
    std::vector<std::int32_t>& first = first_;
    std::vector<std::int32_t>& second = second_;
    first.assign(whole_.size(), -1);
    second.assign(whole_.size(), -1);
    std::map<std::pair<int, int>, std::size_t> shared;
    for (std::size_t g = 0; g < instances_.size(); ++g)
      for (auto p : instances_[g].points) {
        const int gi = static_cast<int>(g);
        if (first[p] < 0) {
          first[p] = gi;
          continue;
        }
        ++shared[std::minmax(first[p], gi)];
        if (second[p] < 0) second[p] = gi;
        else ++shared[std::minmax(second[p], gi)];
      }
    for (const auto& [pair, count] : shared) {
      const std::size_t smaller = std::min(instances_[pair.first].points.size(), instances_[pair.second].points.size());
      if (instances_[pair.first].tile == instances_[pair.second].tile) continue;
      if (static_cast<double>(count) < o_.duplicate_overlap * static_cast<double>(smaller)) continue;
      duplicate_pairs_.push_back(pair);
    }
  }

  // Shared-point pairs of one symmetry (after the joins) are one placement; the kept one is
  // in its own tile's core first, then the larger. Pairs of symmetries that did not join stay
  // two instances of two symmetries (an element can be part of two different repetitions).
  void SettleDuplicates() {
    duplicates_ = UnionFind(instances_.size());
    for (const auto& [a, b] : duplicate_pairs_)
      if (joined_.Find(instances_[a].node) == joined_.Find(instances_[b].node)) duplicates_.Join(a, b);
    kept_.assign(instances_.size(), -1);
    for (std::size_t g = 0; g < instances_.size(); ++g) {
      const int root = static_cast<int>(duplicates_.Find(g));
      int& k = kept_[root];
      if (k < 0 || Better(static_cast<int>(g), k)) k = static_cast<int>(g);
    }
    for (std::size_t g = 0; g < instances_.size(); ++g) {
      const int k = kept_[duplicates_.Find(g)];
      if (k != static_cast<int>(g)) ++out_.stats.duplicates;
    }
  }

  bool Better(int a, int b) const {
    if (instances_[a].in_core != instances_[b].in_core) return instances_[a].in_core;
    return instances_[a].points.size() > instances_[b].points.size();
  }
  int Kept(int g) const { return kept_[duplicates_.Find(g)]; }

  const RigidTransform& Transform(int g) const {
    const Instance& in = instances_[g];
    const Node& n = nodes_[in.node];
    return tiles_[n.tile].symmetries[n.symmetry].instances[in.index];
  }

  // Mean fraction of `src`'s samples that land on the scan when carried by `map` and then by
  // each of `dst`'s instances (at most join_instances of them, spread over the list: the mean
  // is an estimate, and a symmetry of hundreds of windows should not cost hundreds of checks
  // per candidate).
  double Coverage(const Node& src, const RigidTransform& map, int dst) const {
    const Node& d = nodes_[dst];
    if (src.samples.empty() || d.instances == 0) return 0;
    std::vector<Neighbor> nb;
    double sum = 0;
    const int used = std::min(d.instances, o_.join_instances);
    for (int k = 0; k < used; ++k) {
      const int i = static_cast<int>(static_cast<long long>(k) * d.instances / used);
      const RigidTransform t = Transform(d.first_instance + i) * map;
      std::size_t hit = 0;
      for (const auto& p : src.samples) {
        tree_->Knn(t.Apply(p).cast<float>(), 1, nb, static_cast<float>(tol_));
        hit += nb.empty() ? 0 : 1;
      }
      sum += static_cast<double>(hit) / static_cast<double>(src.samples.size());
    }
    return sum / used;
  }

  // Accepts the join a -> b with `map` (a's urshape frame -> b's) when both directions validate.
  bool TryJoin(int a, int b, const RigidTransform& map) {
    ++out_.stats.join_candidates;
    if (Coverage(nodes_[a], map, b) < o_.min_join_coverage) return false;
    if (Coverage(nodes_[b], map.Inverse(), a) < o_.min_join_coverage) return false;
    edges_[a].push_back({b, map});
    edges_[b].push_back({a, map.Inverse()});
    joined_.Join(a, b);
    ++out_.stats.joins;
    return true;
  }

  void JoinByDuplicates() {
    joined_ = UnionFind(nodes_.size());
    edges_.assign(nodes_.size(), {});
    // Two candidate maps per pair of symmetries at most: their duplicates usually agree.
    std::map<std::pair<int, int>, int> tried;
    for (const auto& [ga, gb] : duplicate_pairs_) {
      const int a = instances_[ga].node, b = instances_[gb].node;
      if (joined_.Find(a) == joined_.Find(b) || ++tried[std::minmax(a, b)] > 2) continue;
      TryJoin(a, b, Transform(gb).Inverse() * Transform(ga));
    }
  }

  // Whether b's urshape may be a's turned by `turn` quarter turns about z: similar point
  // counts and bounding boxes (x and y swap under an odd turn).
  bool SimilarSize(const Node& a, const Node& b, int turn) const {
    if (a.points == 0 || b.points == 0 || !a.tree || !b.tree) return false;
    const double r = static_cast<double>(std::max(a.points, b.points)) / static_cast<double>(std::min(a.points, b.points));
    if (r > o_.max_size_ratio) return false;
    const Eigen::Vector3d ea = turn % 2 == 0 ? a.extent : Eigen::Vector3d(a.extent.y(), a.extent.x(), a.extent.z());
    return ((ea - b.extent).cwiseAbs().array() <= 0.2 * ea.cwiseMax(b.extent).array() + eps_feat_).all();
  }

  // ICP of a's samples onto b's urshape from `map`; the fraction within tolerance at the end.
  double Align(const Node& a, const Node& b, RigidTransform& map) const {
    std::vector<Neighbor> nb;
    for (int it = 0; it <= o_.icp_iterations; ++it) {
      Eigen::Matrix3Xd src(3, a.samples.size()), dst(3, a.samples.size());
      int m = 0;
      const double reach = it == 0 ? 4 * eps_feat_ : std::max(tol_, 2 * eps_feat_ / (1 + it));
      for (const auto& p : a.samples) {
        const Eigen::Vector3d q = map.Apply(p);
        b.tree->Knn(q.cast<float>(), 1, nb, static_cast<float>(reach));
        if (nb.empty()) continue;
        src.col(m) = p;
        dst.col(m) = b.positions[nb[0].first].cast<double>();
        ++m;
      }
      // Far from aligned after the first step: not the same shape (most pairs end here).
      if (it == o_.icp_iterations || m < 6 || (it == 0 && m < o_.min_join_coverage * 0.5 * static_cast<double>(a.samples.size()))) break;
      const Eigen::Matrix4d u = Eigen::umeyama(src.leftCols(m), dst.leftCols(m), false);
      map = RigidTransform::Orthonormalized(u.topLeftCorner<3, 3>(), u.topRightCorner<3, 1>());
    }
    // The final fraction at the join tolerance.
    std::size_t hit = 0;
    for (const auto& p : a.samples) {
      b.tree->Knn(map.Apply(p).cast<float>(), 1, nb, static_cast<float>(tol_));
      hit += nb.empty() ? 0 : 1;
    }
    return a.samples.empty() ? 0.0 : static_cast<double>(hit) / static_cast<double>(a.samples.size());
  }

  // Symmetries of different tiles that share no instance: the same element type seen in tiles
  // apart. The urshapes are aligned directly; the instances then decide.
  void JoinByShape() {
    for (std::size_t a = 0; a < nodes_.size(); ++a)
      for (std::size_t b = a + 1; b < nodes_.size(); ++b) {
        if (nodes_[a].tile == nodes_[b].tile || joined_.Find(a) == joined_.Find(b)) continue;
        for (int turn = 0; turn < o_.turns; ++turn) {
          if (!SimilarSize(nodes_[a], nodes_[b], turn)) continue;
          const double angle = turn * M_PI / 2;
          const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
          RigidTransform map = RigidTransform::Orthonormalized(r, nodes_[b].centroid - r * nodes_[a].centroid);
          if (Align(nodes_[a], nodes_[b], map) < o_.min_join_coverage) continue;
          RigidTransform back = map.Inverse();
          if (Align(nodes_[b], nodes_[a], back) < o_.min_join_coverage) continue;
          if (TryJoin(static_cast<int>(a), static_cast<int>(b), map)) break;
        }
      }
  }

  // Alignment samples of `root`'s urshape (its frame is the scan's at its first placement, the
  // identity), from the scan's points and normals; none when the scan has no normals.
  std::vector<ScanSample> RootSamples(int root) const {
    const Node& n = nodes_[root];
    if (!whole_.has_normals() || n.positions.empty() || n.instances == 0) return {};
    const RigidTransform& t0 = Transform(n.first_instance);
    if (t0.RotationAngleTo(RigidTransform()) > 1e-6 || t0.translation().norm() > 1e-9) return {};
    std::vector<std::uint32_t> idx;
    std::vector<Neighbor> nb;
    for (const auto& p : n.positions) {
      tree_->Knn(p, 1, nb, static_cast<float>(tol_));
      if (!nb.empty()) idx.push_back(nb[0].first);
    }
    std::sort(idx.begin(), idx.end());
    idx.erase(std::unique(idx.begin(), idx.end()), idx.end());
    return AlignmentSamples(whole_, idx, eps_feat_, static_cast<std::size_t>(o_.align_samples));
  }

  // `placement` (root urshape -> scan) aligned on the scan, when the alignment converges near it.
  RigidTransform Refine(const std::vector<ScanSample>& samples, const RigidTransform& placement) const {
    if (samples.empty() || o_.align_iterations == 0) return placement;
    ScanAlignmentOptions ao;
    ao.iterations = o_.align_iterations;
    ao.reach = eps_feat_;
    auto aligned = AlignOnScan(whole_, *tree_, samples, placement, ao);
    if (!aligned.ok() || !aligned->has_value()) return placement;
    // A placement that slid far was not the element's: keep the joined one.
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& s : samples) c += s.position;
    c /= static_cast<double>(samples.size());
    if (((*aligned)->Apply(c) - placement.Apply(c)).norm() > eps_feat_) return placement;
    return **aligned;
  }

  struct Group {
    int root = 0;
    std::vector<RigidTransform> instances;     // root urshape frame -> scan
    std::vector<int> found;                    // the tile instance each came from
    std::vector<RigidTransform> inverse;       // of instances
    std::vector<Eigen::Vector3f> shape;        // every member's urshape points, in the root's frame
    std::unique_ptr<KdTree> shape_tree;
    std::size_t covered = 0;
  };

  void BuildGroups() {
    std::map<std::size_t, std::vector<int>> sets;
    for (std::size_t n = 0; n < nodes_.size(); ++n) sets[joined_.Find(n)].push_back(static_cast<int>(n));
    final_.assign(instances_.size(), {-1, -1});
    for (auto& [key, members] : sets) {
      // The root, whose urshape stands for the symmetry: the fullest view of the element, taken
      // from a tile whose core holds it (a tile's padded edge may cut an element).
      const auto view = [&](int m) {
        const Node& n = nodes_[m];
        const bool core = n.points > 0 && tiles_[n.tile].tile.InCore(n.centroid.cast<float>());
        return std::make_pair(core, n.points);
      };
      int root = members[0];
      for (int m : members)
        if (view(m) > view(root)) root = m;
      // Maps member frame -> root frame, along the accepted joins.
      std::map<int, RigidTransform> to_root{{root, RigidTransform()}};
      std::vector<int> queue{root};
      for (std::size_t q = 0; q < queue.size(); ++q)
        for (const Edge& e : edges_[queue[q]])
          if (!to_root.count(e.to)) {
            // e.map: queue[q] -> e.to; so e.to -> root = (queue[q] -> root) * e.map^-1.
            to_root[e.to] = to_root[queue[q]] * e.map.Inverse();
            queue.push_back(e.to);
          }
      const std::vector<ScanSample> samples = RootSamples(root);
      // Joins chain maps tile to tile, and their errors add up along the chain: each member's
      // map is set again by aligning the root's urshape on the scan at the member's first
      // placement, and every placement is aligned on the scan the same way.
      for (int m : queue)
        if (m != root) to_root[m] = Refine(samples, to_root[m].Inverse()).Inverse();
      Group g;
      g.root = root;
      for (int m : queue)
        for (const auto& p : nodes_[m].positions) g.shape.push_back(to_root[m].Apply(p.cast<double>()).cast<float>());
      const Eigen::Vector3d c = nodes_[root].centroid;
      const int gid = static_cast<int>(groups_.size());
      std::vector<int> order = queue;  // root first
      for (int m : order)
        for (int i = 0; i < nodes_[m].instances; ++i) {
          const int inst = nodes_[m].first_instance + i;
          if (Kept(inst) != inst) continue;
          const RigidTransform t = Refine(samples, Transform(inst) * to_root[m].Inverse());
          int same = -1;
          for (std::size_t k = 0; k < g.instances.size() && same < 0; ++k)
            if (g.instances[k].RotationAngleTo(t) < 2.0 * M_PI / 180 &&
                (g.instances[k].Apply(c) - t.Apply(c)).norm() < eps_feat_ && g.instances[k].is_reflection() == t.is_reflection())
              same = static_cast<int>(k);
          if (same >= 0) {
            final_[inst] = {gid, same};
            ++out_.stats.coincident;
            continue;
          }
          final_[inst] = {gid, static_cast<int>(g.instances.size())};
          g.instances.push_back(t);
          g.found.push_back(inst);
        }
      groups_.push_back(std::move(g));
    }
    for (std::size_t g = 0; g < instances_.size(); ++g) final_[g] = final_[Kept(static_cast<int>(g))];
  }

  void AssignLabels() {
    const std::size_t n = whole_.size();
    std::vector<std::int32_t> sym(n, -1), inst(n, -1);
    for (Group& g : groups_) {
      for (const auto& t : g.instances) g.inverse.push_back(t.Inverse());
      if (!g.shape.empty()) g.shape_tree = std::make_unique<KdTree>(g.shape);
    }
    std::vector<Neighbor> nb;
    // Owner tiles first, then overlaps.
    for (int pass = 0; pass < 2; ++pass)
      for (std::size_t t = 0; t < tiles_.size(); ++t) {
        const TileDetection& d = tiles_[t];
        std::vector<int> first_of(d.symmetries.size(), 0);
        for (std::size_t k = 0, s = 0; k < nodes_.size(); ++k)
          if (nodes_[k].tile == static_cast<int>(t)) first_of[s++] = nodes_[k].first_instance;
        for (std::size_t j = 0; j < d.points.size(); ++j) {
          const std::uint32_t p = d.points[j];
          if (sym[p] >= 0 || d.point_symmetry[j] < 0) continue;
          if ((pass == 0) != d.tile.InCore(whole_.positions[p])) continue;
          const auto [g, i] = final_[first_of[d.point_symmetry[j]] + d.point_instance[j]];
          if (g < 0) continue;
          // The label says the point is an image of the urshape: keep it only where the
          // placement carries the urshape (every member's view) onto it.
          const Group& gr = groups_[g];
          const KdTree* urshape = gr.shape_tree.get();
          const float reach = static_cast<float>(o_.label_tolerance_feat * eps_feat_);
          if (urshape && reach > 0) urshape->Knn(gr.inverse[i].Apply(whole_.positions[p].cast<double>()).cast<float>(), 1, nb, reach);
          if (reach > 0 && (!urshape || nb.empty())) {
            ++out_.stats.unsupported_labels;
            continue;
          }
          sym[p] = g;
          inst[p] = i;
        }
      }
    // Counts; symmetries left with fewer than two placements are dropped; the rest ordered by
    // the points they cover.
    std::vector<std::vector<std::size_t>> counts(groups_.size());
    for (std::size_t g = 0; g < groups_.size(); ++g) counts[g].assign(groups_[g].instances.size(), 0);
    for (std::size_t p = 0; p < n; ++p)
      if (sym[p] >= 0) ++counts[sym[p]][inst[p]];
    std::vector<int> order;
    for (std::size_t g = 0; g < groups_.size(); ++g) {
      groups_[g].covered = std::accumulate(counts[g].begin(), counts[g].end(), std::size_t{0});
      if (groups_[g].instances.size() >= 2) order.push_back(static_cast<int>(g));
    }
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return groups_[a].covered > groups_[b].covered; });
    std::vector<int> renumber(groups_.size(), -1);
    for (std::size_t k = 0; k < order.size(); ++k) renumber[order[k]] = static_cast<int>(k);
    for (std::size_t p = 0; p < n; ++p)
      if (sym[p] >= 0) {
        sym[p] = renumber[sym[p]];
        if (sym[p] < 0) inst[p] = -1;
      }
    SymmetryDetection& det = out_.detection;
    for (int g : order) {
      const Group& gr = groups_[g];
      const Node& root = nodes_[gr.root];
      const TileSymmetry& ts = tiles_[root.tile].symmetries[root.symmetry];
      DetectedSymmetry d;
      d.found_by = ts.found_by;
      d.reference = gr.instances[0].Apply(root.centroid);  // the urshape frame becomes the first placement's
      d.instances = gr.instances;
      d.instance_points = counts[g];
      d.urshape_voxels = ts.urshape_voxels;
      d.score = ts.score;
      // The urshape as scan points, at the group's first placement: every member's view.
      std::vector<std::uint32_t> idx;
      const RigidTransform& t0 = gr.instances[0];
      for (const auto& p : gr.shape) {
        tree_->Knn(t0.Apply(p.cast<double>()).cast<float>(), 1, nb, static_cast<float>(tol_));
        if (!nb.empty()) idx.push_back(nb[0].first);
      }
      std::sort(idx.begin(), idx.end());
      idx.erase(std::unique(idx.begin(), idx.end()), idx.end());
      d.urshape_points = std::move(idx);
      // Express the instances relative to instance 0's placement, as DetectSymmetries does
      // (instance 0 = identity, urshape frame = scan frame).
      const RigidTransform to_scan = d.instances[0];
      for (auto& t : d.instances) t = t * to_scan.Inverse();
      det.symmetries.push_back(std::move(d));
    }
    det.point_symmetry = std::move(sym);
    det.point_instance = std::move(inst);
    out_.stats.symmetries = det.symmetries.size();
  }

  const PointCloud& whole_;
  const std::vector<TileDetection>& tiles_;
  const double eps_feat_, tol_;
  const TileMergeOptions& o_;
  std::vector<Node> nodes_;
  std::vector<Instance> instances_;
  std::unique_ptr<KdTree> tree_;
  mutable UnionFind duplicates_{0};
  UnionFind joined_{0};
  std::vector<std::pair<int, int>> duplicate_pairs_;
  std::vector<std::int32_t> first_, second_;  // per scan point: the first two tile instances claiming it
  std::vector<int> kept_;
  std::vector<std::vector<Edge>> edges_;
  std::vector<Group> groups_;
  std::vector<std::pair<int, int>> final_;  // per tile instance: (group, instance in group)
  TileMergeResult out_;
};

}  // namespace

StatusOr<TileMergeResult> MergeTileDetections(const PointCloud& whole, const std::vector<TileDetection>& tiles,
                                              double epsilon_res, double epsilon_feat, const TileMergeOptions& options) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!(epsilon_res > 0) || !(epsilon_feat > 0)) return InvalidArgumentError("MergeTileDetections: eps_res and eps_feat must be > 0");
  return Merger(whole, tiles, epsilon_res, epsilon_feat, options).Run();
}

}  // namespace symscan
