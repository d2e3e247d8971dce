#include "engine/pipeline/grammar_output.h"

#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include "engine/grammar/cut_mesh_by_voxels.h"
#include "engine/grammar/voxel_set_boundary_curves.h"
#include "engine/io/atomic_file.h"
#include "engine/io/mesh_ply_writer.h"

namespace symscan {

namespace {

// A transformation of the mesh's relative frame as it acts on input coordinates.
RigidTransform InInputFrame(const RigidTransform& t, const Eigen::Vector3d& origin) {
  return RigidTransform::Translation(origin) * t * RigidTransform::Translation(-origin);
}

std::string Numbered(const char* prefix, int id, const char* suffix) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%s%03d%s", prefix, id, suffix);
  return buf;
}

std::string DockerFile(int site, bool secondary) {
  return Numbered("dockers/site_", site, secondary ? "_secondary.ply" : "_primary.ply");
}

std::string RuleFile(int rule) { return Numbered("rules/rule_", rule, ".ply"); }

Json InputJson(const GrammarRunResult& r, const GrammarOutputInfo& info) {
  Json in = Json::object();
  in["file"] = info.input_file;
  in["origin"] = Json::array({r.mesh.origin.x(), r.mesh.origin.y(), r.mesh.origin.z()});
  in["r"] = r.r;
  in["r_derivation"] = r.r_given ? "given (--r)" : "1.6 % of the longest bounding-box side";
  in["epsilon_s"] = r.epsilon_s;
  in["faces"] = r.mesh.faces.size();
  in["triangles_used"] = r.voxels.triangles;
  in["degenerate_triangles"] = r.voxels.degenerate;
  in["feature_edges"] = r.voxels.feature_edges;
  in["voxels"] = r.voxels.voxels;
  return in;
}

Json SitesJson(const ShapeGrammar& g) {
  Json sites = Json::array();
  for (const GrammarDockingSite& s : g.sites) {
    Json js = Json::object();
    js["id"] = s.id;
    js["transformation"] = s.transformation;
    js["type"] = ShapeOperationTypeName(s.type);
    js["nonterminal"] = s.nonterminal;
    js["parent"] = s.parent < 0 ? Json() : Json(s.parent);
    js["site_voxels"] = s.site.size();
    js["curve_file"] = "sites.ply";
    js["primary_docker"] = 2 * s.id;
    js["secondary_docker"] = 2 * s.id + 1;
    sites.push_back(std::move(js));
  }
  return sites;
}

// Dockers: two per site (its primary, then its secondary), with the sites inside each.
Json DockersJson(const ShapeGrammar& g) {
  Json dockers = Json::array();
  for (const GrammarDockingSite& s : g.sites)
    for (const bool secondary : {false, true}) {
      Json jd = Json::object();
      jd["id"] = 2 * s.id + (secondary ? 1 : 0);
      jd["site"] = s.id;
      jd["secondary"] = secondary;
      jd["file"] = DockerFile(s.id, secondary);
      jd["voxels"] = (secondary ? s.secondary_docker : s.primary_docker).size();
      std::set<int> contained;  // over all the docker's rules, each site once
      for (const GrammarRule& rule : g.rules)
        if (rule.site == s.id && rule.secondary == secondary) contained.insert(rule.children.begin(), rule.children.end());
      jd["contained_sites"] = std::vector<int>(contained.begin(), contained.end());
      dockers.push_back(std::move(jd));
    }
  return dockers;
}

Json RulesJson(const ShapeGrammar& g) {
  Json rules = Json::array();
  for (const GrammarRule& rule : g.rules) {
    Json jr = Json::object();
    jr["id"] = rule.id;
    jr["lhs"] = rule.nonterminal < 0 ? Json("S") : Json(rule.nonterminal);
    jr["docker"] = rule.site < 0 ? Json() : Json(2 * rule.site + (rule.secondary ? 1 : 0));
    Json children = Json::array(), nts = Json::array();
    for (int c : rule.children) children.push_back(c), nts.push_back(g.sites[c].nonterminal);
    jr["sites"] = std::move(children);
    jr["nonterminals"] = std::move(nts);
    jr["terminal_voxels"] = rule.terminal.size();
    jr["terminal_file"] = rule.site < 0 && !rule.terminal.empty() ? Json(RuleFile(rule.id)) : Json();
    rules.push_back(std::move(jr));
  }
  return rules;
}

Json GridsJson(const ShapeGrammar& g) {
  Json grids = Json::array();
  for (const GrammarGrid& grid : g.grids) {
    Json jg = Json::object();
    jg["id"] = grid.id;
    jg["k"] = grid.k;
    jg["generators"] = grid.generators;
    jg["counts"] = grid.counts;
    jg["insert_site"] = grid.insert_site;
    jg["delete_site"] = grid.delete_site;
    grids.push_back(std::move(jg));
  }
  return grids;
}

std::string Describe(const RigidTransform& t) {
  std::ostringstream s;
  const double angle = t.RotationAngleTo(RigidTransform()) * 180.0 / M_PI;
  s << (t.is_reflection() ? "reflection" : angle < 1e-6 ? "translation" : "rotation");
  if (!t.is_reflection() && angle >= 1e-6) s << " " << angle << " deg";
  s << ", t = (" << t.translation().x() << ", " << t.translation().y() << ", " << t.translation().z() << ")";
  return s.str();
}

}  // namespace

Json GrammarJson(const GrammarRunResult& r, const GrammarOutputInfo& info) {
  const ShapeGrammar& g = r.grammar;
  Json j = Json::object();
  j["format"] = "symscan.grammar/1";
  j["input"] = InputJson(r, info);
  j["candidates"] = {{"detected_symmetries", r.detected_symmetries}, {"transformations", r.candidates}};
  Json transformations = Json::array();
  for (std::size_t t = 0; t < g.transformations.size(); ++t) {
    const RigidTransform abs = InInputFrame(g.transformations[t], r.mesh.origin);
    transformations.push_back({{"id", t}, {"matrix", abs.RowMajor()}, {"reflection", abs.is_reflection()}});
  }
  j["transformations"] = std::move(transformations);
  j["docking_sites"] = SitesJson(g);
  j["dockers"] = DockersJson(g);
  Json nts = Json::array();
  for (std::size_t n = 0; n < g.nonterminals.size(); ++n) nts.push_back({{"id", n}, {"sites", g.nonterminals[n]}});
  j["nonterminals"] = std::move(nts);
  j["rules"] = RulesJson(g);
  j["grids"] = GridsJson(g);
  j["stats"] = {{"transformations", g.stats.transformations}, {"operations", g.stats.operations},
                {"colliding", g.stats.colliding}, {"not_cutting", g.stats.not_cutting},
                {"little_symmetric", g.stats.little_symmetric}};
  j["empty_reason"] = g.empty_reason.empty() ? Json() : Json(g.empty_reason);
  Json timings = Json::object();
  for (const StageTiming& t : r.timings) timings[t.stage] = t.seconds;
  j["timings_s"] = std::move(timings);
  j["peak_memory_mb"] = r.peak_memory_mb;
  return j;
}

std::string GrammarText(const GrammarRunResult& r, const GrammarOutputInfo& info) {
  const ShapeGrammar& g = r.grammar;
  std::ostringstream s;
  s << "# symscan grammar of " << info.input_file << ": r = " << r.r << ", eps_s = " << r.epsilon_s << ", "
    << g.sites.size() << " docking sites, " << g.nonterminals.size() << " non-terminals, " << g.rules.size()
    << " rules, " << g.grids.size() << " grids\n";
  if (!g.empty_reason.empty()) s << "# empty: " << g.empty_reason << "\n";
  for (std::size_t t = 0; t < g.transformations.size(); ++t)
    s << "# T" << t << ": " << Describe(InInputFrame(g.transformations[t], r.mesh.origin)) << "\n";
  for (const GrammarDockingSite& site : g.sites)
    s << "# site " << site.id << ": " << ShapeOperationTypeName(site.type) << " under T" << site.transformation
      << ", non-terminal N" << site.nonterminal << (site.parent >= 0 ? ", inside the docker of site " + std::to_string(site.parent) : "")
      << "\n";
  for (const GrammarRule& rule : g.rules) {
    s << (rule.nonterminal < 0 ? std::string("S") : "N" + std::to_string(rule.nonterminal)) << " ->";
    for (int c : rule.children) s << " N" << g.sites[c].nonterminal << "@site" << c;
    s << " + terminal(" << rule.terminal.size() << " voxels";
    if (rule.site >= 0) s << ", " << (rule.secondary ? "secondary" : "primary") << " docker of site " << rule.site;
    s << ")    [rule " << rule.id << "]\n";
  }
  for (const GrammarGrid& grid : g.grids) {
    s << "grid " << grid.id << ": " << grid.k << "-grid,";
    for (std::size_t k = 0; k < grid.generators.size(); ++k)
      s << " T" << grid.generators[k] << " x " << grid.counts[k];
    s << " (insert site " << grid.insert_site << ", delete site " << grid.delete_site << ")\n";
  }
  return s.str();
}

Status WriteGrammarOutput(const GrammarRunResult& r, const std::string& dir, const GrammarOutputInfo& info,
                          Progress& progress) {
  if (!r.geometry) return InvalidArgumentError("WriteGrammarOutput: the result has no voxel geometry");
  const MeshVoxelGeometry& geometry = *r.geometry;
  const ShapeGrammar& g = r.grammar;
  std::error_code ec;
  for (const char* sub : {"", "dockers", "rules"}) {
    std::filesystem::create_directories(std::filesystem::path(dir) / sub, ec);
    if (ec) return InvalidArgumentError("WriteGrammarOutput: cannot create directory " + dir + "/" + sub + ": " + ec.message());
  }
  const std::string base = dir + "/";
  // Site curves: where each docker meets its site.
  MeshPlyContent curves;
  curves.origin = r.mesh.origin;
  MeshPlyIntProperty site_id{"site", {}}, nonterminal{"nonterminal", {}}, secondary{"secondary", {}};
  for (const GrammarDockingSite& s : g.sites)
    for (const bool second : {false, true}) {
      SYMSCAN_ASSIGN_OR_RETURN(auto segments,
                               VoxelSetBoundaryCurves(r.mesh, geometry, second ? s.secondary_docker : s.primary_docker,
                                                      second ? s.secondary_site : s.site));
      for (const auto& seg : segments) {
        curves.segments.push_back(seg);
        site_id.values.push_back(s.id);
        nonterminal.values.push_back(s.nonterminal);
        secondary.values.push_back(second ? 1 : 0);
      }
    }
  curves.segment_properties = {site_id, nonterminal, secondary};
  curves.comments = {"symscan docking-site curves: site, nonterminal, secondary (0 primary, 1 secondary)"};
  SYMSCAN_RETURN_IF_ERROR(WriteMeshPly(base + "sites.ply", curves));
  // Dockers and the start symbol's terminals (a docker rule's terminal is its docker's file
  // outside the dockers of the rule's sites), cut out of the mesh along the voxel boundaries,
  // in parallel: each piece is its own file.
  struct Piece {
    const std::vector<std::uint32_t>* voxels;
    int nonterminal;
    std::string file;
  };
  std::vector<Piece> pieces;
  for (const GrammarDockingSite& s : g.sites) {
    pieces.push_back({&s.primary_docker, s.nonterminal, DockerFile(s.id, false)});
    pieces.push_back({&s.secondary_docker, s.nonterminal, DockerFile(s.id, true)});
  }
  for (const GrammarRule& rule : g.rules)
    if (rule.site < 0 && !rule.terminal.empty()) pieces.push_back({&rule.terminal, rule.nonterminal, RuleFile(rule.id)});
  std::vector<Status> written(pieces.size());
  tbb::parallel_for(std::size_t{0}, pieces.size(), [&](std::size_t k) {
    written[k] = [&]() -> Status {
      if (progress.was_interrupted()) return CancelledError("WriteGrammarOutput: cancelled");
      SYMSCAN_ASSIGN_OR_RETURN(const TriangleMesh piece, CutMeshByVoxels(r.mesh, geometry, *pieces[k].voxels, {}, progress));
      MeshPlyContent content;
      content.mesh = &piece;
      content.face_properties = {{"nonterminal", std::vector<std::int32_t>(piece.faces.size(), pieces[k].nonterminal)}};
      return WriteMeshPly(base + pieces[k].file, content);
    }();
  });
  for (const Status& st : written) SYMSCAN_RETURN_IF_ERROR(st);
  SYMSCAN_RETURN_IF_ERROR(WriteTextFile(base + "grammar.txt", GrammarText(r, info)));
  return WriteTextFile(base + "grammar.json", DumpJson(GrammarJson(r, info)));
}

}  // namespace symscan
