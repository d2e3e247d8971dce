#include "engine/pipeline/features_output.h"

#include <filesystem>

#include <nlohmann/json.hpp>

#include "engine/io/atomic_file.h"
#include "engine/io/ply_writer.h"
#include "engine/visualize/render_points.h"

namespace symscan {
namespace {

Json Vec(const Eigen::Vector3f& v) { return Json::array({v.x(), v.y(), v.z()}); }
Json Vec(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

}  // namespace

Json LineProbeJson(const FeaturesResult& r) {
  Json probe = Json::object();
  probe["probed_points"] = r.line_probe.probed_points;
  probe["samples"] = r.line_probe.samples;
  probe["clusters"] = r.line_probe.clusters;
  probe["decided"] = r.line_probed;
  return probe;
}

Json FeaturesStatsJson(const FeaturesResult& r, const FeaturesOutputInfo& info) {
  Json s = Json::object();
  s["format"] = "symscan.features_stats/1";
  s["input"]["path"] = info.input_path;
  s["input"]["format"] = info.format;
  s["input"]["points"] = info.input_points;
  s["input"]["dropped_non_finite"] = info.dropped_non_finite;
  s["input"]["from_mesh"] = r.from_mesh;
  s["origin"] = Vec(r.cloud.origin);
  s["points"] = r.cloud.size();
  s["spacing"] = r.sampling.spacing;
  s["spacing_area_weighted"] = r.sampling.spacing_area_weighted;
  s["spacing_density"] = r.sampling.spacing_density;
  s["noise"] = r.sampling.noise;
  s["epsilon_res"] = r.epsilon_res.value;
  s["epsilon_res_estimated"] = r.epsilon_res.estimated;
  s["epsilon_res_derivation"] = r.epsilon_res.derivation;
  s["epsilon_feat"] = r.epsilon_feat;
  s["normals_estimated"] = r.normals_estimated;
  s["noise_adapted_features"] = r.noise_adapted;
  if (r.line_probe.probed_points > 0) s["line_probe"] = LineProbeJson(r);
  s["line_samples"] = r.lines.size();
  s["line_clusters"] = r.graph.clusters.size();
  s["graph_edges"] = r.graph.edges.size();
  s["bases"] = r.bases.size();
  Json& ls = s["line_extraction"];
  if (r.from_mesh && r.mesh_line_stats.runs > 0) {
    ls["method"] = "exact_mesh";
    ls["crease_edges"] = r.mesh_line_stats.crease_edges;
    ls["border_edges"] = r.mesh_line_stats.border_edges;
    ls["intersection_segments"] = r.mesh_line_stats.intersection_segments;
    ls["runs"] = r.mesh_line_stats.runs;
  } else {
    ls["method"] = "mls";
    ls["seeds"] = r.line_stats.seeds;
    ls["rejected_few_neighbors"] = r.line_stats.rejected_few_neighbors;
    ls["rejected_slippage"] = r.line_stats.rejected_slippage;
    ls["rejected_moved"] = r.line_stats.rejected_moved;
    ls["rejected_flat"] = r.line_stats.rejected_flat;
    ls["rejected_tight_arc"] = r.line_stats.rejected_tight_arc;
    ls["merged"] = r.line_stats.merged;
    ls["traced"] = r.line_stats.traced;
    Json& b = ls["border"];
    b = Json::object();
    b["samples"] = r.border_stats.kept;
    b["border_points"] = r.border_stats.border_points;
    b["view_border_points"] = r.border_stats.view_border_points;
    b["candidates"] = r.border_stats.candidates;
    b["rejected_few_points"] = r.border_stats.rejected_few_points;
    b["rejected_residual"] = r.border_stats.rejected_residual;
    b["rejected_tight_arc"] = r.border_stats.rejected_tight_arc;
    b["rejected_near_line"] = r.border_stats.rejected_near_line;
  }
  Json& t = s["timings_s"];
  t = Json::object();
  double total = info.read_seconds;
  t["read"] = info.read_seconds;
  for (const auto& st : r.timings) {
    t[st.stage] = st.seconds;
    total += st.seconds;
  }
  t["total"] = total;
  s["peak_memory_mb"] = r.peak_memory_mb;
  s["warnings"] = r.warnings;
  return s;
}

Status WriteFeaturesOutput(const std::string& dir, const FeaturesResult& r, const FeaturesOutputInfo& info) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return InvalidArgumentError("WriteFeaturesOutput: cannot create directory " + dir + ": " + ec.message());
  PointCloud lines;
  lines.origin = r.cloud.origin;
  const std::size_t n = r.lines.size();
  lines.positions.resize(n);
  lines.normals.resize(n);
  lines.colors.resize(n);
  std::vector<float> tx(n), ty(n), tz(n), kl(n), ks(n), st(n), quality(n);
  std::vector<std::int32_t> cl(n);
  for (std::size_t i = 0; i < n; ++i) {
    const LineSample& l = r.lines[i];
    lines.positions[i] = l.position;
    lines.normals[i] = l.normal;
    tx[i] = l.tangent.x(), ty[i] = l.tangent.y(), tz[i] = l.tangent.z();
    kl[i] = l.line_curvature, ks[i] = l.surface_curvature, st[i] = l.strength;
    cl[i] = i < r.graph.cluster_of.size() ? static_cast<std::int32_t>(r.graph.cluster_of[i]) : -1;
    quality[i] = static_cast<float>(cl[i]);
    lines.colors[i] = LabelColor(cl[i]);
  }
  // scalar_ names: CloudCompare loads only prefixed PLY properties as scalar fields; MeshLab
  // shows `quality`.
  SYMSCAN_RETURN_IF_ERROR(WritePly(dir + "/lines.ply", lines,
                                   {{"scalar_tx", tx}, {"scalar_ty", ty}, {"scalar_tz", tz}, {"scalar_line_curvature", kl},
                                    {"scalar_surface_curvature", ks}, {"scalar_strength", st}, {"scalar_cluster", cl},
                                    {"quality", quality}},
                                   {.absolute = info.frame == OutputFrame::kInput}));
  Json b = Json::object();
  b["format"] = "symscan.bases/1";
  b["origin"] = Vec(r.cloud.origin);
  Json list = Json::array();
  for (std::size_t i = 0; i < r.bases.size(); ++i) {
    const Base& base = r.bases[i];
    Json j = Json::object();
    j["id"] = i;
    j["cluster_a"] = base.cluster_a;
    j["cluster_b"] = base.cluster_b;
    j["sample_a"] = base.sample_a;
    j["sample_b"] = base.sample_b;
    j["corner"] = Vec(base.corner);
    j["axes"] = Json::array({base.frame(0, 0), base.frame(1, 0), base.frame(2, 0), base.frame(0, 1), base.frame(1, 1),
                             base.frame(2, 1), base.frame(0, 2), base.frame(1, 2), base.frame(2, 2)});
    j["curvature_a"] = base.descriptor.curvature_a;
    j["curvature_b"] = base.descriptor.curvature_b;
    j["surface_curvature"] = base.descriptor.surface_curvature;
    j["angle_rad"] = base.descriptor.angle;
    j["both_straight"] = base.descriptor.both_straight;
    list.push_back(std::move(j));
  }
  b["bases"] = std::move(list);
  SYMSCAN_RETURN_IF_ERROR(WriteTextFile(dir + "/bases.json", DumpJson(b, 1)));
  return WriteTextFile(dir + "/stats.json", DumpJson(FeaturesStatsJson(r, info)));
}

}  // namespace symscan
