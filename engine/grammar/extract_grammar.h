// ExtractGrammar: a context-free shape grammar read off the r-symmetries of a mesh (thesis
// 5.1.4), with its 1-grids (thesis 5.1.4, "regular grids").
//
// For every candidate transformation T (and its inverse, added when missing) the elementary
// shape operations of T are found (FindElementaryDockingSites); colliding ones are dropped.
// Each remaining operation's primary docking site alpha is a docking site of the grammar, with
// two dockers that fit it: its primary docker D_alpha and, mapped back by T^-1, its secondary
// docker D_T(alpha).
//
// - Containment tree: a site beta lies under a voxel region X (a docker, or the whole model
//   at the root) when beta's site voxels lie inside X; its parent is the smallest such docker.
// - Conflicts: two sites conflict when their site voxels intersect.
// - Rules: for each docker (and the root) the direct children are the sites inside it that lie
//   in no other site's docker inside it. Conflicts among them are resolved by sampling
//   maximal independent sets (`rule_trials` trials, each from a different start, thesis:
//   10), with one hierarchy level unfolded: the children of a conflicting child take part too,
//   in conflict with their parent. Each distinct set {beta_1..beta_k} gives one rule
//   nonterminal(alpha) -> beta_1 .. beta_k + the terminal remainder D \ (D_beta_1 .. D_beta_k).
// - Non-terminals: sites of the same shape are one non-terminal: a candidate transformation
//   carries at least `same_shape_fraction` of one's site voxels onto the other's, both ways.
// - 1-grids: FindOneGrids (engine/grammar/find_one_grids.h).
//
// Voxel ids are those of the geometry; lists are sorted. Deterministic for a given seed;
// parallel inside (the r-symmetries).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/grammar/elementary_docking_sites.h"
#include "engine/grammar/find_one_grids.h"
#include "engine/grammar/mesh_voxel_geometry.h"
#include "engine/grammar/r_symmetry.h"
#include "engine/grammar/same_transformation.h"

namespace symscan {

struct GrammarOptions {
  RSymmetryOptions symmetry = {};    // r must be set (> 0)
  DockingSiteOptions sites = {};
  int rule_trials = 10;              // sampled maximal independent sets per docker (thesis 5.1.4); [1, 1000]
  double same_shape_fraction = 0.9;  // site voxels that must map onto each other for one non-terminal; (0, 1]
  // Beyond the thesis: a transformation whose r-symmetric region covers less than this share of
  // the voxels gives no docking sites. A docking site needs symmetric geometry around its
  // docker, and a map of one small piece onto another (a relation between window corners) only
  // gives operations whose dockers are nearly the whole model. [0, 1).
  double min_symmetric_share = 0.1;
  OneGridOptions grids = {};
  std::size_t max_transformations = 4096;  // candidates (inverses included) beyond this: RESOURCE_EXHAUSTED
  std::uint64_t seed = 1;            // for the independent-set sampling
  Status Validate() const;
};

struct GrammarDockingSite {
  int id = 0;
  int transformation = 0;            // index into ShapeGrammar::transformations
  ShapeOperationType type = ShapeOperationType::kReplace;
  int nonterminal = 0;               // index into ShapeGrammar::nonterminals
  int parent = -1;                   // site whose docker holds it (containment tree); -1 = the root
  std::vector<std::uint32_t> site;   // alpha
  std::vector<std::uint32_t> primary_docker;
  std::vector<std::uint32_t> secondary_docker;  // where T(D_alpha) goes; its rules' geometry is T^-1 of it
  std::vector<std::uint32_t> secondary_site;
};

struct GrammarRule {
  int id = 0;
  int nonterminal = -1;              // left-hand side; -1 = the start symbol (the whole model)
  int site = -1;                     // the docking site whose docker it is (-1 for the start symbol)
  bool secondary = false;            // the secondary docker (mapped by T^-1 into the site)
  std::vector<int> children;         // docking sites (non-terminals) inside, pairwise free of conflicts
  std::vector<std::uint32_t> terminal;  // the docker's voxels outside the children's dockers
};

struct GrammarStats {
  std::size_t candidates = 0;        // transformations given
  std::size_t transformations = 0;   // with the inverses added, duplicates removed
  std::size_t operations = 0;        // elementary operations found
  std::size_t colliding = 0;         // dropped for collisions
  std::size_t little_symmetric = 0;  // transformations below min_symmetric_share
  std::size_t not_cutting = 0;       // components whose sites did not cut the model in two
};

struct ShapeGrammar {
  std::vector<RigidTransform> transformations;
  std::vector<GrammarDockingSite> sites;
  std::vector<std::vector<int>> nonterminals;  // the sites of each non-terminal
  std::vector<GrammarRule> rules;              // the start symbol's rules first
  std::vector<GrammarGrid> grids;
  GrammarStats stats;
  std::string empty_reason;                    // why there is no docking site, when there is none
};

// `candidates`: rigid motions in the geometry's frame (chapter 4's verified instance maps and
// relations). INVALID_ARGUMENT for bad options, RESOURCE_EXHAUSTED beyond max_transformations,
// CANCELLED when stopped. A model without operations gives a grammar of one rule (the whole
// model as terminal) and empty_reason set.
StatusOr<ShapeGrammar> ExtractGrammar(const MeshVoxelGeometry& geometry, const std::vector<RigidTransform>& candidates,
                                      const GrammarOptions& options, Progress& progress = NullProgress());

}  // namespace symscan
