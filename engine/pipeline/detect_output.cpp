#include "engine/pipeline/detect_output.h"

#include <filesystem>

#include <nlohmann/json.hpp>

#include "engine/io/atomic_file.h"
#include "engine/io/ply_writer.h"
#include "engine/pipeline/nothing_found.h"
#include "engine/visualize/render_points.h"

namespace symscan {
namespace {

Json Matrix(const RigidTransform& t) { return t.RowMajor(); }
Json Vec3(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

// The frame result.json's transforms, offsets and points are written in (OutputFrame).
// Transforms act on local coordinates (input minus origin); in the input frame they act on
// the input's own: shift by -origin, transform, shift back.
struct ResultFrame {
  ResultFrame(const FeaturesOutputInfo& info, const Eigen::Vector3d& origin)
      : is_input(info.frame == OutputFrame::kInput),
        origin(origin),
        to_input(RigidTransform::Translation(origin)),
        to_local(RigidTransform::Translation(-origin)) {}
  RigidTransform Transform(const RigidTransform& t) const { return is_input ? to_input * t * to_local : t; }
  Eigen::Vector3d Point(const Eigen::Vector3d& local) const { return is_input ? Eigen::Vector3d(local + origin) : local; }
  // The offset d of the plane n.x = d given in local coordinates.
  double PlaneOffset(const Eigen::Vector3d& n, double local_offset) const {
    return local_offset + (is_input ? n.dot(origin) : 0.0);
  }

  bool is_input;
  Eigen::Vector3d origin;
  RigidTransform to_input, to_local;
};

Json InputJson(const FeaturesResult& f, const FeaturesOutputInfo& info) {
  Json in = Json::object();
  in["path"] = info.input_path;
  in["format"] = info.format;
  in["points"] = f.cloud.size();
  in["dropped_non_finite"] = info.dropped_non_finite;
  in["origin"] = Vec3(f.cloud.origin);
  return in;
}

// parameters: the features stage's settings and what it derived from the scan.
Json FeatureParametersJson(const FeaturesResult& f, const DetectOptions& o) {
  Json p = Json::object();
  p["epsilon_res"] = f.epsilon_res.value;
  p["epsilon_res_estimated"] = f.epsilon_res.estimated;
  p["epsilon_res_derivation"] = f.epsilon_res.derivation;
  p["epsilon_feat"] = f.epsilon_feat;
  p["fine_fallback_ratio"] = o.features.fine_fallback_ratio;
  p["thin_fallback_factor"] = o.features.thin_fallback_factor;
  p["noise_adapted_features"] = f.noise_adapted;
  if (f.line_probe.probed_points > 0) p["line_probe"] = LineProbeJson(f);
  p["normal_smoothing"] = o.features.normal_smoothing;
  p["normal_smoothing_neighbors"] = o.features.normal_smoothing_neighbors;
  p["normal_smoothing_max_angle"] = o.features.normal_smoothing_max_angle;
  p["corner_window_scale"] = o.features.lines.corner_window_scale;
  p["trace_rounds"] = o.features.lines.trace_rounds;
  p["trace_step"] = o.features.lines.trace_step;
  p["border_lines"] = o.features.border_lines;
  p["border_min_gap_deg"] = o.features.border.min_gap_deg;
  p["border_min_beyond_points"] = o.features.border.min_beyond_points;
  p["noisy_features_above_noise_res"] = o.features.noisy.above_noise_res;
  p["noisy_features_normal_smoothing"] = o.features.noisy.normal_smoothing;
  p["noisy_features_smoothing_neighbors"] = o.features.noisy.smoothing_neighbors;
  p["noisy_features_max_slippage_ratio"] = o.features.noisy.max_slippage_ratio;
  p["noisy_features_straight_curvature"] = o.features.noisy.straight_curvature;
  p["noisy_features_normal_flip_cos"] = o.features.noisy.normal_flip_cos;
  p["noisy_features_normal_smoothing_max_angle"] = o.features.noisy.normal_smoothing_max_angle;
  p["noisy_features_probe_fraction"] = o.features.noisy.probe_fraction;
  p["noisy_features_probe_block_feat"] = o.features.noisy.probe_block_feat;
  p["noisy_features_probe_min_samples"] = o.features.noisy.probe_min_samples;
  p["seed"] = o.features.seed;
  p["threads"] = o.features.threads;
  return p;
}

// parameters: symmetry detection's settings, lengths in input units where they are derived.
Json SymmetryParametersJson(const FeaturesResult& f, const DetectOptions& o) {
  const SymmetryDetectionOptions& s = o.symmetry;
  const double eps_res = f.epsilon_res.value;
  Json p = Json::object();
  p["max_outer"] = s.max_outer;
  p["min_points"] = s.min_points;
  p["max_failed_rounds"] = s.max_failed_rounds;
  p["search_failed_rounds"] = s.search_failed_rounds;
  p["max_global_fraction"] = s.max_global_fraction;
  p["early_completion"] = s.early_completion;
  p["inner_trials"] = s.inner.trials;
  p["candidates"] = s.candidates.candidates;
  p["max_block_fraction"] = s.candidates.max_block_fraction;
  p["min_growth_gain"] = s.candidates.min_growth_gain;
  p["min_match_score"] = s.inner.min_match_score;
  p["min_segment_weight"] = s.inner.min_segment_weight;
  p["max_growth"] = s.inner.max_growth;
  p["max_growth_segments"] = s.inner.max_growth_segments;
  p["max_candidates_per_trial"] = s.inner.max_candidates_per_trial;
  p["exact_lines"] = f.exact_lines;
  p["exact_angle_tolerance_deg"] = s.inner.exact_angle_tolerance_deg;
  p["exact_normal_tolerance_deg"] = s.inner.exact_normal_tolerance_deg;
  p["preempt_sample"] = s.inner.preempt_sample;
  p["preempt_keep"] = s.inner.preempt_keep;
  p["icl_iterations"] = s.inner.icl_iterations;
  p["icl_max_samples"] = s.inner.icl_max_samples;
  // Line queries consider the 4 nearest samples within 3 sigma + eps_feat (IclOptions::candidate_radius).
  p["line_candidate_radius"] = 3 * s.inner.icl_sigma_res * eps_res + f.epsilon_feat;
  p["voxel_size"] = s.validation.voxel_size_res * eps_res;
  p["max_normal_angle_deg"] = s.validation.max_normal_angle_deg;
  p["reference_candidates"] = s.validation.reference_candidates;
  p["relation_tolerance"] = s.relation_tolerance_feat * f.epsilon_feat;
  p["relation_tolerance_feat"] = s.relation_tolerance_feat;
  p["same_rotation_deg"] = s.same_rotation_deg;
  p["completion_same_turn_deg"] = s.completion.same_turn_deg;
  p["oriented_planes"] = s.validation.oriented_planes;
  p["max_outlier_fraction"] = s.validation.max_outlier_fraction;
  p["offset_spread"] = s.validation.offset_spread;
  p["fit_spacing"] = s.validation.fit_spacing_res * eps_res;
  p["seed_screen_fraction"] = s.validation.seed_screen_fraction;
  p["min_feature_voxels"] = s.validation.min_feature_voxels;
  p["min_feature_support"] = s.validation.min_feature_support;
  p["min_feature_constraint"] = s.validation.min_feature_constraint;
  p["score_exponent"] = s.validation.score_exponent;
  p["lattice_rounds"] = s.lattice.rounds;
  p["lattice_seeds"] = s.lattice.seeds;
  p["lattice_steps"] = s.lattice.steps;
  p["lattice_scan_alignment_iterations"] = s.lattice.scan_alignment_iterations;
  p["mirror_rounds"] = s.mirror.rounds;
  p["mirror_candidates"] = s.mirror.candidates;
  p["mirror_mirrors_per_seed"] = s.mirror.mirrors_per_seed;
  p["mirror_keep_disjoint"] = s.mirror.keep_disjoint;
  p["lattice_keep_disjoint"] = s.lattice.keep_disjoint;
  p["candidates_keep_disjoint"] = s.candidates.keep_disjoint;
  p["candidates_disjoint_min_score_fraction"] = s.candidates.disjoint_min_score_fraction;
  p["refinement_max_added_per_instance"] = s.refinement.max_added_per_instance;
  p["mirror_merge_fraction"] = s.mirror.merge_fraction;
  p["mirror_merge_min_contact"] = s.mirror.merge_min_contact;
  p["mirror_min_support"] = s.mirror.min_support;
  p["completion_line_scores"] = s.completion.max_line_scores;
  p["completion_min_support"] = s.completion.min_support;
  p["completion_coarse_alignment"] = s.completion.coarse_alignment;
  p["completion_scan_alignment_iterations"] = s.completion.scan_alignment_iterations;
  p["completion_scan_alignment_voxels"] = s.completion.scan_alignment_voxels;
  p["completion_screen_voxels"] = s.completion.screen_voxels;
  p["completion_screen_relax"] = s.completion.screen_relax;
  p["completion_doubled_steps"] = s.completion.doubled_steps;
  p["free_point_trees"] = s.free_point_trees;
  p["gap_closing_reach_voxels"] = s.gap_closing.reach_voxels;
  p["gap_closing_max_offset_res"] = s.gap_closing.max_offset_res;
  p["gap_closing_max_normal_angle_deg"] = s.gap_closing.max_normal_angle_deg;
  p["max_hole_fraction"] = s.validation.max_hole_fraction;
  p["max_flat_steps"] = s.validation.max_flat_steps;
  p["max_flat_bridge"] = s.validation.max_flat_bridge;
  p["flat_radius_comp"] = s.validation.flat_radius_comp;
  p["fill_max_ratio"] = s.validation.fill_max_ratio;
  p["max_offset_res"] = s.validation.max_offset_res;
  p["comparison_radius_cells"] = s.validation.comparison_radius_cells;
  p["flat_variation"] = s.validation.flat_variation;
  p["flat_noise_factor"] = s.validation.flat_noise_factor;
  p["fit_fraction"] = s.validation.fit_fraction;
  p["validation_min_points"] = s.validation.min_points;
  p["validation_max_voxels"] = s.validation.max_voxels;
  return p;
}

Json SegmentParametersJson(const SegmentCopiesOptions& g) {
  Json p = Json::object();
  p["enabled"] = g.enabled;
  p["cell_res"] = g.support.cell_res;
  p["support_max_angle_deg"] = g.support.max_angle_deg;
  p["support_max_offset_res"] = g.support.max_offset_res;
  p["support_min_area_fraction"] = g.support.min_area_fraction;
  p["support_reach_cells"] = g.support.reach_cells;
  p["link_cells"] = g.link_cells;
  p["min_segment_points"] = g.min_segment_points;
  p["min_group_points"] = g.min_group_points;
  p["max_segments"] = g.max_segments;
  p["max_size_ratio"] = g.max_size_ratio;
  p["spin_steps"] = g.spin_steps;
  p["refine_candidates"] = g.refine_candidates;
  p["tolerance_res"] = g.tolerance_res;
  p["tolerance_noise"] = g.tolerance_noise;
  p["min_cover"] = g.min_cover;
  p["strict_cover"] = g.strict_cover;
  p["min_best_cover"] = g.min_best_cover;
  p["complete"] = g.complete;
  p["split_mesh_parts"] = g.split_mesh_parts;
  p["split_concave"] = g.split_concave;
  p["concave_min_bend_deg"] = g.concave.min_bend_deg;
  p["concave_neighbours"] = g.concave.neighbours;
  p["concave_crease_curvature_res"] = g.concave.crease_curvature_res;
  p["concave_weak_crease_fraction"] = g.concave.weak_crease_fraction;
  return p;
}

Json GlobalReflectionParametersJson(const GlobalReflectionOptions& g) {
  Json p = Json::object();
  p["enabled"] = g.enabled;
  p["sample_points"] = g.sample_points;
  p["grid_cells"] = g.grid_cells;
  p["bin_deg"] = g.bin_deg;
  p["bin_offset"] = g.bin_offset;
  p["candidates"] = g.candidates;
  p["iterations"] = g.iterations;
  p["normal_tolerance_deg"] = g.normal_tolerance_deg;
  p["land_tolerance_res"] = g.land_tolerance_res;
  p["min_support"] = g.min_support;
  p["min_pin"] = g.min_pin;
  p["max_slide_res"] = g.max_slide_res;
  p["max_centre_distance"] = g.max_centre_distance;
  p["merge_deg"] = g.merge_deg;
  p["merge_offset"] = g.merge_offset;
  return p;
}

// The effective parameters, one flat object (docs/output-format.md, "parameters").
Json ParametersJson(const FeaturesResult& f, const DetectOptions& o) {
  Json p = FeatureParametersJson(f, o);
  p.update(SymmetryParametersJson(f, o));
  p["noise"] = f.sampling.noise;
  p["base_pair_distance"] = f.bases_used.max_pair_distance.value_or(0.0);
  p["base_far_partners"] = f.bases_used.far_partners;
  p["segment_copies"] = SegmentParametersJson(o.symmetry.segments);
  p["instance_verification"] = Json::object({{"enabled", o.symmetry.verification.enabled},
                                             {"tolerance_res", o.symmetry.verification.tolerance_res},
                                             {"min_landing", o.symmetry.verification.min_landing},
                                             {"samples", o.symmetry.verification.samples},
                                             {"max_support_share", o.symmetry.verification.max_support_share}});
  p["global_reflections"] = GlobalReflectionParametersJson(o.global_reflections);
  p["reflection_snap"] = Json::object({{"enabled", o.reflection_snap.enabled},
                                       {"max_angle_deg", o.reflection_snap.max_angle_deg},
                                       {"max_offset_res", o.reflection_snap.max_offset_res},
                                       {"tolerance_res", o.reflection_snap.tolerance_res},
                                       {"min_relative_landing", o.reflection_snap.min_relative_landing},
                                       {"samples", o.reflection_snap.samples}});
  p["reconstruct"] = o.reconstruct;
  return p;
}

Json SymmetriesJson(const SymmetryDetection& detection, const ResultFrame& frame) {
  Json syms = Json::array();
  for (std::size_t s = 0; s < detection.symmetries.size(); ++s) {
    const DetectedSymmetry& d = detection.symmetries[s];
    Json js = Json::object();
    js["id"] = s;
    js["found_by"] = SymmetrySourceName(d.found_by);
    js["score"] = d.score;
    js["urshape_file"] = "urshape_" + std::to_string(s) + ".ply";
    js["urshape_points"] = d.urshape_points.size();
    js["urshape_voxels"] = d.urshape_voxels;
    js["filled_voxels"] = d.filled_voxels;
    Json inst = Json::array();
    for (std::size_t i = 0; i < d.instances.size(); ++i) {
      Json ji = Json::object();
      ji["id"] = i;
      ji["transform"] = Matrix(frame.Transform(d.instances[i]));
      ji["transform_local"] = Matrix(d.instances[i]);
      ji["reflection"] = d.instances[i].is_reflection();
      ji["points"] = d.instance_points[i];
      inst.push_back(std::move(ji));
    }
    js["instances"] = std::move(inst);
    js["refinement"]["added_by_bases"] = d.refinement.added_by_bases;
    js["refinement"]["added_by_prediction"] = d.refinement.added_by_prediction;
    js["refinement"]["added_by_lattice_steps"] = d.refinement.added_by_lattice;
    js["refinement"]["not_validated"] = d.refinement.not_validated;
    js["added_by_completion"] = d.added_by_completion;
    js["merged_mirror_finds"] = d.merged_mirror_finds;
    syms.push_back(std::move(js));
  }
  return syms;
}

Json RelationsJson(const SymmetryDetection& detection, const ResultFrame& frame) {
  Json rel = Json::array();
  for (const auto& x : detection.relations) {
    Json jr = Json::object();
    jr["transform"] = Matrix(frame.Transform(x.transform));
    jr["transform_local"] = Matrix(x.transform);
    jr["reflection"] = x.transform.is_reflection();
    jr["support"] = x.support;
    jr["symmetry"] = x.symmetry;
    rel.push_back(std::move(jr));
  }
  return rel;
}

// Seconds per stage, reading the input first; "total" is their sum.
Json TimingsJson(const DetectResult& r, const FeaturesOutputInfo& info) {
  Json t = Json::object();
  double total = info.read_seconds;
  t["read"] = info.read_seconds;
  for (const auto& st : r.features.timings) t[st.stage] = st.seconds, total += st.seconds;
  for (const auto& st : r.timings) t[st.stage] = st.seconds, total += st.seconds;
  t["total"] = total;
  // Parts of symmetry_detection (already in the total).
  t["symmetry_detection.inner_loop"] = r.detection.inner_loop_s;
  t["symmetry_detection.validation"] = r.detection.validation_s;
  t["symmetry_detection.refinement"] = r.detection.refinement_s;
  t["symmetry_detection.completion"] = r.detection.completion_s;
  t["symmetry_detection.gap_closing"] = r.detection.gap_closing_s;
  t["symmetry_detection.segment_copies"] = r.detection.segments_s;
  return t;
}

Json GlobalReflectionsJson(const GlobalReflectionResult& result, const ResultFrame& frame) {
  Json gr = Json::array();
  for (const GlobalReflection& g : result.planes) {
    Json jg = Json::object();
    jg["normal"] = Vec3(g.normal);
    jg["offset"] = frame.PlaneOffset(g.normal, g.offset);
    jg["offset_local"] = g.offset;
    jg["support"] = g.support;
    jg["rms"] = g.rms;
    jg["slide"] = g.slide;
    jg["pin"] = g.pin;
    jg["axial"] = g.axial;
    if (g.axial) {
      jg["axis_point"] = Vec3(frame.Point(g.axis_point));
      jg["axis_direction"] = Vec3(g.axis_direction);
    }
    jg["transform"] = Matrix(frame.Transform(RigidTransform::PlaneReflection(g.normal, g.offset)));
    gr.push_back(std::move(jg));
  }
  return gr;
}

Json FunnelJson(const DetectionFunnel& u) {
  Json fu = Json::object();
  fu["bases"] = u.bases;
  fu["line_candidates"] = u.line_candidates;
  fu["validations"] = u.validations;
  fu["grew"] = u.grew;
  fu["evidence_rejected"] = u.evidence_rejected;
  fu["below_min_points"] = u.below_min_points;
  fu["largest_cover"] = u.largest_cover;
  fu["deferred_global"] = u.deferred_global;
  fu["segments"] = u.segments;
  fu["segment_comparisons"] = u.segment_comparisons;
  fu["segments_cut"] = u.segments_cut;
  fu["concave_parts"] = u.concave_parts;
  fu["segment_groups"] = u.segment_groups;
  fu["unverified_instances"] = u.unverified_instances;
  fu["unverified_symmetries"] = u.unverified_symmetries;
  fu["snapped_reflections"] = u.snapped_reflections;
  return fu;
}

}  // namespace

Json DetectResultJson(const DetectResult& r, const DetectOptions& o, const FeaturesOutputInfo& info) {
  const FeaturesResult& f = r.features;
  const ResultFrame frame(info, f.cloud.origin);
  Json j = Json::object();
  j["format"] = "symscan.result/1";
  j["output_frame"] = frame.is_input ? "input" : "local";
  j["input"] = InputJson(f, info);
  j["parameters"] = ParametersJson(f, o);
  j["symmetries"] = SymmetriesJson(r.detection, frame);
  j["relations"] = RelationsJson(r.detection, frame);
  j["timings_s"] = TimingsJson(r, info);
  j["peak_memory_mb"] = r.peak_memory_mb;
  j["warnings"] = f.warnings;
  j["global_reflections"] = GlobalReflectionsJson(r.global_reflections, frame);
  j["funnel"] = FunnelJson(r.detection.funnel);
  const std::string why = NothingFoundReason(r, o);
  j["nothing_found"] = why.empty() ? Json() : Json(why);
  if (info.tile) j["tile"] = *info.tile;
  if (info.tiles) j["tiles"] = *info.tiles;
  return j;
}

Status WriteDetectOutput(const std::string& dir, const DetectResult& r, const DetectOptions& o, const FeaturesOutputInfo& info) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return InvalidArgumentError("WriteDetectOutput: cannot create directory " + dir + ": " + ec.message());
  const FeaturesResult& f = r.features;
  // labels.ply in input order: features.cloud is Z-ordered, input_index maps back.
  const std::size_t n = f.cloud.size();
  const bool mapped = f.input_index.size() == n && !f.from_mesh;
  const auto at = [&](std::size_t i) { return mapped ? f.input_index[i] : i; };
  PointCloud in_order;
  in_order.origin = f.cloud.origin;
  in_order.positions.resize(n);
  in_order.normals.resize(f.cloud.has_normals() ? n : 0);
  in_order.colors.resize(n);
  std::vector<std::int32_t> sym(n, -1), inst(n, -1), source(n, -1);
  std::vector<float> quality(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t dst = at(i);
    in_order.positions[dst] = f.cloud.positions[i];
    if (f.cloud.has_normals()) in_order.normals[dst] = f.cloud.normals[i];
    sym[dst] = r.detection.point_symmetry[i];
    inst[dst] = r.detection.point_instance[i];
    quality[dst] = static_cast<float>(sym[dst]);
    in_order.colors[dst] = LabelColor(sym[dst]);
  }
  // scalar_ names: CloudCompare loads only prefixed PLY properties as scalar fields; MeshLab
  // shows `quality`. The input's own attributes follow, under names no viewer mistakes for ours.
  std::vector<PlyProperty> columns = {{"scalar_symmetry", sym}, {"scalar_instance", inst}, {"quality", quality}};
  if (!f.from_mesh) {
    for (std::size_t k = 0; k < n; ++k)
      source[k] = static_cast<std::int32_t>(f.source_index.size() == n ? f.source_index[k] : k);
    columns.push_back({"scalar_input_index", source});
    if (f.cloud.has_intensity()) {
      std::vector<float> intensity(n);
      for (std::size_t i = 0; i < n; ++i) intensity[at(i)] = f.cloud.intensity[i];
      columns.push_back({"scalar_intensity", std::move(intensity)});
    }
    if (f.classification.size() == n)
      columns.push_back({"scalar_classification", std::vector<std::int32_t>(f.classification.begin(), f.classification.end())});
    if (f.cloud.has_colors()) {
      std::vector<std::int32_t> red(n), green(n), blue(n);
      for (std::size_t i = 0; i < n; ++i) {
        red[at(i)] = f.cloud.colors[i][0];
        green[at(i)] = f.cloud.colors[i][1];
        blue[at(i)] = f.cloud.colors[i][2];
      }
      columns.push_back({"scalar_input_red", std::move(red)});
      columns.push_back({"scalar_input_green", std::move(green)});
      columns.push_back({"scalar_input_blue", std::move(blue)});
    }
  }
  const bool absolute = info.frame == OutputFrame::kInput;
  SYMSCAN_RETURN_IF_ERROR(WritePly(dir + "/labels.ply", in_order, columns, {.write_intensity = false, .absolute = absolute}));
  for (std::size_t s = 0; s < r.detection.symmetries.size(); ++s) {
    const DetectedSymmetry& d = r.detection.symmetries[s];
    PointCloud u;
    u.origin = f.cloud.origin;
    for (auto idx : d.urshape_points) {
      u.positions.push_back(f.cloud.positions[idx]);
      u.normals.push_back(f.cloud.normals[idx]);
    }
    SYMSCAN_RETURN_IF_ERROR(WritePly(dir + "/urshape_" + std::to_string(s) + ".ply", u, {}, {.absolute = absolute}));
  }
  if (r.reconstructed) SYMSCAN_RETURN_IF_ERROR(WritePly(dir + "/reconstructed.ply", *r.reconstructed, {}, {.absolute = absolute}));
  return WriteTextFile(dir + "/result.json", DumpJson(DetectResultJson(r, o, info)));
}

StatusOr<std::vector<std::int32_t>> LabelsPerRecord(const DetectResult& r, std::size_t records, bool instance) {
  const FeaturesResult& f = r.features;
  const std::size_t n = f.cloud.size();
  if (f.from_mesh) return InvalidArgumentError("LabelsPerRecord: the input was a mesh (labels are on its samples)");
  if (n > records || f.input_index.size() != n) return InvalidArgumentError("LabelsPerRecord: the result does not match the input's records");
  std::vector<std::int32_t> out(records, -1);
  const auto& labels = instance ? r.detection.point_instance : r.detection.point_symmetry;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t kept = f.input_index[i];
    const std::uint64_t record = f.source_index.size() == n ? f.source_index[kept] : kept;
    if (record >= records) return InvalidArgumentError("LabelsPerRecord: a point's record index lies past the input's records");
    out[record] = labels[i];
  }
  return out;
}

}  // namespace symscan
