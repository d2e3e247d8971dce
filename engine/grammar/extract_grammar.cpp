#include "engine/grammar/extract_grammar.h"

#include <algorithm>
#include <iterator>
#include <map>
#include <numeric>
#include <random>
#include <set>

#include "engine/core/union_find.h"

namespace symscan {

Status GrammarOptions::Validate() const {
  SYMSCAN_RETURN_IF_ERROR(symmetry.Validate());
  SYMSCAN_RETURN_IF_ERROR(sites.Validate());
  SYMSCAN_RETURN_IF_ERROR(grids.Validate());
  SYMSCAN_RETURN_IF_ERROR(CheckRange("GrammarOptions.rule_trials", rule_trials, 1, 1000));
  if (!(same_shape_fraction > 0 && same_shape_fraction <= 1))
    return InvalidArgumentError("GrammarOptions.same_shape_fraction must be in (0, 1], got " +
                                std::to_string(same_shape_fraction));
  if (max_transformations < 1) return InvalidArgumentError("GrammarOptions.max_transformations must be >= 1");
  if (!(min_symmetric_share >= 0 && min_symmetric_share < 1))
    return InvalidArgumentError("GrammarOptions.min_symmetric_share must be in [0, 1), got " +
                                std::to_string(min_symmetric_share));
  return Status::Ok();
}

namespace {

using Voxels = std::vector<std::uint32_t>;

bool Intersects(const Voxels& a, const Voxels& b) {
  auto i = a.begin(), j = b.begin();
  while (i != a.end() && j != b.end()) {
    if (*i == *j) return true;
    *i < *j ? ++i : ++j;
  }
  return false;
}

Voxels Minus(const Voxels& a, const Voxels& b) {
  Voxels out;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

// Share of `a`'s voxels that `T` carries onto voxels of `b`.
double MappedShare(const MeshVoxelGeometry& g, const Voxels& a, const RigidTransform& T, const Voxels& b) {
  std::size_t hit = 0;
  for (std::uint32_t i : a) {
    const std::int64_t u = g.Find(g.IndexOf(T.Apply(g.Center(i))));
    if (u >= 0 && std::binary_search(b.begin(), b.end(), static_cast<std::uint32_t>(u))) ++hit;
  }
  return a.empty() ? 0 : static_cast<double>(hit) / static_cast<double>(a.size());
}

struct Transformations {
  std::vector<RigidTransform> list;
  std::vector<int> inverse;
};

StatusOr<Transformations> WithInverses(const MeshVoxelGeometry& g, const std::vector<RigidTransform>& candidates,
                                       std::size_t max_count) {
  // Motions that move no point of the model by a quarter voxel apart are one.
  const double tol = std::max(g.offset_tolerance(), 0.25 * g.voxel_size());
  Transformations out;
  auto find = [&](const RigidTransform& t) -> int {
    for (std::size_t i = 0; i < out.list.size(); ++i)
      if (SameTransformation(out.list[i], t, g.bbox_min(), g.bbox_max(), tol)) return static_cast<int>(i);
    return -1;
  };
  for (const RigidTransform& c : candidates) {
    if (SameTransformation(c, RigidTransform(), g.bbox_min(), g.bbox_max(), tol)) continue;  // the identity changes nothing
    for (const RigidTransform& t : {c, c.Inverse()})
      if (find(t) < 0) out.list.push_back(t);
    if (out.list.size() > max_count)
      return ResourceExhaustedError("ExtractGrammar: more than " + std::to_string(max_count) +
                                    " distinct transformations (inverses included); raise max_transformations");
  }
  for (const RigidTransform& t : out.list) out.inverse.push_back(find(t.Inverse()));
  return out;
}

// Which sites lie inside which: computed once, since the rules ask for every docker.
struct Containment {
  Containment(const std::vector<GrammarDockingSite>& sites, std::size_t voxels, double tolerance)
      : sites(sites), tolerance(tolerance), mark(voxels, 0), in_docker(sites.size()) {
    for (const auto& d : sites) in_docker[d.id] = SitesInside(d.primary_docker);
  }
  // Per site: 1 when its site voxels lie inside `region`.
  std::vector<char> SitesInside(const Voxels& region) {
    for (std::uint32_t i : region) mark[i] = 1;
    std::vector<char> out(sites.size(), 0);
    for (const auto& s : sites) {
      std::size_t outside = 0;
      for (std::uint32_t i : s.site) outside += !mark[i];
      out[s.id] = !s.site.empty() && static_cast<double>(outside) <= tolerance * static_cast<double>(s.site.size());
    }
    for (std::uint32_t i : region) mark[i] = 0;
    return out;
  }
  const std::vector<GrammarDockingSite>& sites;
  double tolerance;
  std::vector<char> mark;
  std::vector<std::vector<char>> in_docker;  // [d][s]: site s inside the primary docker of d
};

// The direct children of region X: sites inside X that lie in no other such site's docker.
std::vector<int> DirectChildren(Containment& containment, const Voxels& region, int owner) {
  const auto& sites = containment.sites;
  const std::vector<char> inside_region =
      owner >= 0 && &region == &sites[owner].primary_docker ? containment.in_docker[owner] : containment.SitesInside(region);
  std::vector<int> inside;
  for (const auto& s : sites)
    if (s.id != owner && inside_region[s.id] && s.primary_docker.size() < region.size()) inside.push_back(s.id);
  std::vector<int> direct;
  for (int s : inside) {
    const bool nested = std::any_of(inside.begin(), inside.end(), [&](int d) {
      return d != s && sites[d].primary_docker.size() > sites[s].primary_docker.size() && containment.in_docker[d][s];
    });
    if (!nested) direct.push_back(s);
  }
  return direct;
}

// Distinct maximal independent sets of the conflict graph over `nodes`, sampled from
// `trials` different starts (thesis 5.1.4).
std::vector<std::vector<int>> SampleIndependentSets(const std::vector<int>& nodes,
                                                    const std::vector<std::vector<char>>& conflict, int trials,
                                                    std::mt19937_64& rng) {
  std::set<std::vector<int>> found;
  const std::size_t n = nodes.size();
  if (n == 0) return {{}};
  std::vector<std::size_t> starts(n);
  std::iota(starts.begin(), starts.end(), 0);
  std::shuffle(starts.begin(), starts.end(), rng);
  for (int t = 0; t < trials && static_cast<std::size_t>(t) < n; ++t) {
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<std::size_t> chosen = {starts[t]};
    for (std::size_t i : order) {
      if (i == starts[t]) continue;
      if (std::none_of(chosen.begin(), chosen.end(), [&](std::size_t c) { return conflict[i][c]; })) chosen.push_back(i);
    }
    std::vector<int> set;
    for (std::size_t i : chosen) set.push_back(nodes[i]);
    std::sort(set.begin(), set.end());
    found.insert(set);
  }
  return {found.begin(), found.end()};
}

// The rules of one docker (or the start symbol): one per sampled conflict-free set of its
// children, the unfolded grandchildren of conflicting children included.
void AddRules(Containment& containment, const Voxels& region, int owner, bool secondary, int nonterminal,
              const GrammarOptions& options, std::mt19937_64& rng, std::vector<GrammarRule>& rules) {
  const std::vector<GrammarDockingSite>& sites = containment.sites;
  std::vector<int> nodes = DirectChildren(containment, region, owner);
  std::vector<int> parent_of(sites.size(), -1);
  const std::size_t direct = nodes.size();
  for (std::size_t a = 0; a < direct; ++a) {
    const bool conflicting = std::any_of(nodes.begin(), nodes.begin() + direct, [&](int b) {
      return b != nodes[a] && Intersects(sites[nodes[a]].site, sites[b].site);
    });
    if (!conflicting) continue;
    for (int c : DirectChildren(containment, sites[nodes[a]].primary_docker, nodes[a]))
      if (std::find(nodes.begin(), nodes.end(), c) == nodes.end()) nodes.push_back(c), parent_of[c] = nodes[a];
  }
  std::vector<std::vector<char>> conflict(nodes.size(), std::vector<char>(nodes.size(), 0));
  for (std::size_t a = 0; a < nodes.size(); ++a)
    for (std::size_t b = 0; b < nodes.size(); ++b)
      conflict[a][b] = a != b && (Intersects(sites[nodes[a]].site, sites[nodes[b]].site) ||
                                  parent_of[nodes[a]] == nodes[b] || parent_of[nodes[b]] == nodes[a]);
  for (const std::vector<int>& set : SampleIndependentSets(nodes, conflict, options.rule_trials, rng)) {
    GrammarRule rule;
    rule.id = static_cast<int>(rules.size());
    rule.nonterminal = nonterminal;
    rule.site = owner;
    rule.secondary = secondary;
    rule.children = set;
    Voxels covered;
    for (int c : set) {
      Voxels merged;
      std::set_union(covered.begin(), covered.end(), sites[c].primary_docker.begin(), sites[c].primary_docker.end(),
                     std::back_inserter(merged));
      covered.swap(merged);
    }
    rule.terminal = Minus(region, covered);
    rules.push_back(std::move(rule));
  }
}


// Non-terminals: sites of the same shape under a transformation (or the identity).
std::vector<std::vector<int>> MergeByShape(const MeshVoxelGeometry& g, std::vector<GrammarDockingSite>& sites,
                                           const std::vector<RigidTransform>& transformations, double fraction) {
  UnionFind classes(sites.size());
  std::vector<RigidTransform> maps = transformations;
  maps.emplace_back();
  // A map that carries one site onto the other carries its centroid onto the other's.
  std::vector<Eigen::Vector3d> centroid(sites.size(), Eigen::Vector3d::Zero());
  for (const auto& s : sites) {
    for (std::uint32_t i : s.site) centroid[s.id] += g.Center(i);
    if (!s.site.empty()) centroid[s.id] /= static_cast<double>(s.site.size());
  }
  const double near = 2 * g.voxel_size();
  for (std::size_t a = 0; a < sites.size(); ++a)
    for (std::size_t b = a + 1; b < sites.size(); ++b) {
      const double na = static_cast<double>(sites[a].site.size()), nb = static_cast<double>(sites[b].site.size());
      if (std::min(na, nb) < fraction * std::max(na, nb)) continue;
      for (const RigidTransform& T : maps)
        if ((T.Apply(centroid[a]) - centroid[b]).norm() <= near &&
            MappedShare(g, sites[a].site, T, sites[b].site) >= fraction &&
            MappedShare(g, sites[b].site, T.Inverse(), sites[a].site) >= fraction) {
          classes.Join(a, b);
          break;
        }
    }
  std::map<std::size_t, int> index;
  std::vector<std::vector<int>> nonterminals;
  for (auto& s : sites) {
    const std::size_t root = classes.Find(static_cast<std::size_t>(s.id));
    auto [it, fresh] = index.emplace(root, static_cast<int>(nonterminals.size()));
    if (fresh) nonterminals.emplace_back();
    s.nonterminal = it->second;
    nonterminals[it->second].push_back(s.id);
  }
  return nonterminals;
}

}  // namespace

StatusOr<ShapeGrammar> ExtractGrammar(const MeshVoxelGeometry& geometry, const std::vector<RigidTransform>& candidates,
                                      const GrammarOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  ShapeGrammar out;
  out.stats.candidates = candidates.size();
  SYMSCAN_ASSIGN_OR_RETURN(Transformations transformations,
                           WithInverses(geometry, candidates, options.max_transformations));
  out.transformations = transformations.list;
  out.stats.transformations = out.transformations.size();
  SYMSCAN_ASSIGN_OR_RETURN(const RSymmetrySolver solver, RSymmetrySolver::Create(geometry, options.symmetry, progress));
  const std::size_t nt = out.transformations.size();
  // Docking sites: every non-colliding elementary operation of every transformation. A
  // transformation and its inverse are computed together; an r-symmetry is kept afterwards only
  // where a grid may need it (a transformation with a delete operation), so memory stays at a
  // few symmetries, not one per transformation.
  std::vector<RSymmetry> symmetries(nt);
  std::vector<TransformationOperations> per_transformation(nt);
  std::vector<char> done(nt, 0);
  auto operations_of = [&](std::size_t t) -> Status {
    TransformationOperations& ops = per_transformation[t];
    ops.transformation = static_cast<int>(t);
    ops.inverse = transformations.inverse[t];
    if (ops.inverse < 0) return Status::Ok();
    if (static_cast<double>(symmetries[t].r_symmetric_count) <
        options.min_symmetric_share * static_cast<double>(geometry.size())) {
      ++out.stats.little_symmetric;
      return Status::Ok();
    }
    SYMSCAN_ASSIGN_OR_RETURN(DockingSiteResult found,
                             FindElementaryDockingSites(geometry, out.transformations[t], symmetries[t],
                                                        symmetries[ops.inverse], options.sites));
    out.stats.not_cutting += found.not_cutting;
    for (ElementaryOperation& op : found.operations) {
      ++out.stats.operations;
      if (op.is_colliding()) {
        ++out.stats.colliding;
        continue;
      }
      GrammarDockingSite site;
      site.id = static_cast<int>(out.sites.size());
      site.transformation = static_cast<int>(t);
      site.type = op.type;
      site.site = std::move(op.primary_site);
      site.primary_docker = std::move(op.primary_docker);
      site.secondary_docker = std::move(op.secondary_docker);
      site.secondary_site = std::move(op.secondary_site);
      if (site.type == ShapeOperationType::kInsert) ops.insert_sites.push_back(site.id);
      if (site.type == ShapeOperationType::kDelete) {
        ops.delete_sites.push_back(site.id);
        ops.delete_secondary_dockers.push_back(site.secondary_docker);
      }
      out.sites.push_back(std::move(site));
    }
    return Status::Ok();
  };
  for (std::size_t t = 0; t < nt; ++t) {
    if (done[t]) continue;
    if (progress.was_interrupted(static_cast<int>(60.0 * t / std::max<std::size_t>(nt, 1))))
      return CancelledError("ExtractGrammar: cancelled");
    const int u = transformations.inverse[t];
    std::vector<std::size_t> pair = {t};
    if (u >= 0 && static_cast<std::size_t>(u) != t) pair.push_back(static_cast<std::size_t>(u));
    for (std::size_t k : pair) {
      SYMSCAN_ASSIGN_OR_RETURN(symmetries[k], solver.Compute(out.transformations[k], progress));
    }
    for (std::size_t k : pair) {
      SYMSCAN_RETURN_IF_ERROR(operations_of(k));
      done[k] = 1;
    }
    for (std::size_t k : pair)
      if (per_transformation[k].delete_sites.empty()) symmetries[k] = RSymmetry();
  }
  if (progress.was_interrupted(70)) return CancelledError("ExtractGrammar: cancelled");
  // Containment tree: the parent is the smallest docker holding the site.
  Containment containment(out.sites, geometry.size(), options.sites.containment_tolerance);
  for (auto& s : out.sites) {
    std::size_t best = SIZE_MAX;
    for (const auto& d : out.sites)
      if (d.id != s.id && d.primary_docker.size() > s.primary_docker.size() && d.primary_docker.size() < best &&
          containment.in_docker[d.id][s.id])
        best = d.primary_docker.size(), s.parent = d.id;
  }
  out.nonterminals = MergeByShape(geometry, out.sites, out.transformations, options.same_shape_fraction);
  // Rules: the start symbol's first, then each site's primary and secondary dockers.
  std::mt19937_64 rng(options.seed);
  Voxels everything(geometry.size());
  std::iota(everything.begin(), everything.end(), 0);
  AddRules(containment, everything, -1, false, -1, options, rng, out.rules);
  for (const auto& s : out.sites) {
    AddRules(containment, s.primary_docker, s.id, false, s.nonterminal, options, rng, out.rules);
    AddRules(containment, s.secondary_docker, s.id, true, s.nonterminal, options, rng, out.rules);
  }
  if (progress.was_interrupted(85)) return CancelledError("ExtractGrammar: cancelled");
  std::vector<const RSymmetry*> forward(nt);
  for (std::size_t t = 0; t < nt; ++t) forward[t] = &symmetries[t];
  SYMSCAN_ASSIGN_OR_RETURN(out.grids,
                           FindOneGrids(solver, out.transformations, forward, per_transformation, options.grids, progress));
  if (out.sites.empty()) {
    if (candidates.empty())
      out.empty_reason = "no candidate transformation: the symmetry detection found no partial symmetry";
    else
      out.empty_reason = "none of the " + std::to_string(nt) +
                         " transformations leaves a non-symmetric region enclosed by r-symmetric geometry (" +
                         std::to_string(out.stats.little_symmetric) + " are r-symmetric on less than " +
                         std::to_string(options.min_symmetric_share) + " of the model, " +
                         std::to_string(out.stats.colliding) + " operations collided, " +
                         std::to_string(out.stats.not_cutting) + " did not cut the model in two)";
  }
  return out;
}

}  // namespace symscan
